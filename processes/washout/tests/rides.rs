//! Whole rides a rider can give (issue 8) through the bicycle dynamics and
//! the default washout, workspace stage included: every commanded leg stays
//! within its stroke less the supervisor's margin and within the
//! supervisor's velocity and acceleration limits (and the washout's own,
//! tighter ones), and the safety supervisor, engaged over the commands,
//! neither rejects nor changes a single one.

use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S as DT;
use hexacue_common::wire::{ControlCommand, DriverInput, ServoFeedback, SupervisorState};
use hexacue_common::Pose;
use hexacue_dynamics::Bicycle;
use hexacue_input::{Scenario, ScenarioFrame};
use hexacue_kinematics::supervisor::{Supervisor, SupervisorInput};
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutMode};
use proptest::prelude::*;

/// Drives that follow the command exactly.
fn feedback(legs: &[f64; 6]) -> ServoFeedback {
    ServoFeedback {
        actual_leg_m: *legs,
        statusword: [0x0027; 6],
        ..ServoFeedback::default()
    }
}

/// What a ride did to the legs.
#[derive(Debug, Default)]
struct Legs {
    min_gap_m: f64,
    peak_v: f64,
    peak_a: f64,
    peak_j: f64,
    interventions: u64,
    rejected: u64,
    limited: u64,
}

/// Ride `inputs` (one per frame) through dynamics, washout and the
/// supervisor; check every frame against the limits.
fn ride(cfg: &Config, mode: WashoutMode, inputs: impl Iterator<Item = DriverInput>) -> Legs {
    let rig = StewartPlatform::new(&cfg.kinematics).expect("rig");
    let mut wcfg = cfg.washout.clone();
    wcfg.mode = mode;
    let mut washout = Washout::new(&wcfg, rig.clone(), DT).expect("washout");
    let mut bike = Bicycle::new(&cfg.dynamics).expect("bicycle");
    let mut sup = Supervisor::new(&cfg.graph, rig.clone()).expect("supervisor");
    sup.control(ControlCommand::Engage);
    let mut out_legs = rig.inverse(&Pose::NEUTRAL);
    for _ in 0..500 {
        let o = sup.check(&SupervisorInput {
            command: Some(&Pose::NEUTRAL),
            missed: 0,
            feedback: Some(&feedback(&out_legs)),
            feedback_lost: false,
        });
        out_legs = o.legs_m;
        if o.state == SupervisorState::Running {
            break;
        }
    }
    let (i0, r0) = (sup.interventions(), sup.rejected());
    let s = &cfg.graph.supervisor;
    let w = &cfg.washout.workspace;
    let (lo, hi) = (
        rig.leg_min_m() + s.leg_margin_m,
        rig.leg_max_m() - s.leg_margin_m,
    );
    let mut legs = Legs {
        min_gap_m: f64::INFINITY,
        ..Legs::default()
    };
    let (mut p, mut v, mut a) = (rig.inverse(&Pose::NEUTRAL), [0.0; 6], [0.0; 6]);
    for (k, d) in inputs.enumerate() {
        let m = bike.step(&d, DT);
        let o = washout.step(&m.specific_force_mps2, &m.angular_velocity_rad_s);
        let l = rig.inverse(&o.pose);
        for i in 0..6 {
            let vi = (l[i] - p[i]) / DT;
            let ai = (vi - v[i]) / DT;
            let ji = (ai - a[i]) / DT;
            legs.min_gap_m = legs.min_gap_m.min(l[i] - lo).min(hi - l[i]);
            legs.peak_v = legs.peak_v.max(vi.abs());
            legs.peak_a = legs.peak_a.max(ai.abs());
            legs.peak_j = legs.peak_j.max(ji.abs());
            assert!(l[i] >= lo && l[i] <= hi, "frame {k}: leg {i} = {} m", l[i]);
            assert!(vi.abs() <= s.leg_velocity_max_mps, "frame {k}: v {vi}");
            assert!(ai.abs() <= s.leg_acceleration_max_mps2, "frame {k}: a {ai}");
            (v[i], a[i]) = (vi, ai);
        }
        p = l;
        legs.limited += u64::from(o.workspace.limited);
        let so = sup.check(&SupervisorInput {
            command: Some(&o.pose),
            missed: 0,
            feedback: Some(&feedback(&out_legs)),
            feedback_lost: false,
        });
        out_legs = so.legs_m;
    }
    legs.interventions = sup.interventions() - i0;
    legs.rejected = sup.rejected() - r0;
    // The washout's own limits, with 2 % for the easing's discretization.
    assert!(legs.peak_v <= w.leg_velocity_max_mps * 1.02, "{legs:?}");
    assert!(
        legs.peak_a <= w.leg_acceleration_max_mps2 * 1.02,
        "{legs:?}"
    );
    assert!(legs.peak_j <= w.leg_jerk_max_mps3 * 1.02, "{legs:?}");
    legs
}

/// The frames of a seeded random ride.
fn random_ride(cfg: &Config, seed: u64) -> Vec<DriverInput> {
    let sc = Scenario::parse(&format!("builtin:random:{seed}"), cfg).expect("ride");
    (0..(sc.duration_s() / DT).round() as usize)
        .map(|k| match sc.sample(k as f64 * DT) {
            ScenarioFrame::Driver(d) => d,
            ScenarioFrame::Motion(_) => unreachable!("a driver ride"),
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Random whole rides of any amplitude, torque and change period, both
    /// modes: every leg within the stroke less the supervisor's margin and
    /// within its velocity and acceleration limits, every frame; the
    /// supervisor changes and rejects nothing.
    #[test]
    fn random_rides_keep_every_leg_within_the_supervisor_limits(
        seed in any::<u64>(),
        steer in 0.05f64..0.785,
        torque in 10.0f64..250.0,
        change_max in 0.25f64..3.0,
        fuzzy in any::<bool>(),
    ) {
        let mut cfg = Config::default();
        let r = &mut cfg.sim.random;
        r.steer_amplitude_rad = steer;
        r.pedal_torque_max_nm = torque;
        r.change_min_s = 0.02f64.max(change_max / 8.0);
        r.change_max_s = change_max;
        r.ramp_s = r.ramp_s.min(r.change_min_s);
        r.duration_s = 40.0;
        let mode = if fuzzy { WashoutMode::Fuzzy } else { WashoutMode::Fixed };
        let legs = ride(&cfg, mode, random_ride(&cfg, seed).into_iter());
        prop_assert_eq!(legs.rejected, 0, "{:?}", legs);
        prop_assert_eq!(legs.interventions, 0, "{:?}", legs);
    }
}

/// Issue 8's gentle sine ride and the figure6 ride: inside, untouched by the
/// supervisor, and on figure6 the workspace stage never needs its leg limits.
#[test]
fn issue_rides_stay_inside_without_the_supervisor() {
    let cfg = Config::default();
    for mode in [WashoutMode::Fixed, WashoutMode::Fuzzy] {
        let gentle = (0..3000).map(|k| DriverInput {
            steer_rad: 0.15 * (std::f64::consts::TAU * 0.3 * k as f64 * DT).sin(),
            pedal_torque_nm: 40.0,
            brake: 0.0,
        });
        let legs = ride(&cfg, mode, gentle);
        eprintln!("gentle sine, {mode:?}: {legs:?}");
        assert_eq!((legs.interventions, legs.rejected), (0, 0), "{legs:?}");
        let fig6 = Scenario::parse("builtin:figure6", &cfg).expect("figure6");
        let inputs = (0..3000).map(|k| match fig6.sample(k as f64 * DT) {
            ScenarioFrame::Driver(d) => d,
            ScenarioFrame::Motion(_) => unreachable!(),
        });
        let legs = ride(&cfg, mode, inputs);
        eprintln!("figure6, {mode:?}: {legs:?}");
        assert_eq!((legs.interventions, legs.rejected, legs.limited), (0, 0, 0));
    }
}
