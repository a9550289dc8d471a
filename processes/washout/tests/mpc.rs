//! The model-predictive mode (`washout.mode = "mpc"`) through the public
//! API: every leg within its limits on random rides with extreme but
//! admissible input, the fallback to the classical output on an injected
//! solver failure, bumpless live switches between the three modes.

use hexacue_common::config::kinematics::KinematicsConfig;
use hexacue_common::config::plausibility::PlausibilityConfig;
use hexacue_common::config::workspace::WorkspaceConfig;
use hexacue_common::constants::{FRAME_PERIOD_S as DT, GRAVITY_MPS2 as G};
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutConfig, WashoutMode};
use proptest::prelude::*;

fn rig() -> StewartPlatform {
    StewartPlatform::new(&KinematicsConfig::default()).expect("default rig")
}

fn washout(mode: WashoutMode) -> Washout {
    let cfg = WashoutConfig {
        mode,
        ..WashoutConfig::default()
    };
    Washout::new(&cfg, rig(), DT).expect("valid config")
}

/// Leg lengths, velocities and accelerations of a pose stream against the
/// workspace stage's limits (finite differences, as the supervisor
/// measures them); the worst use of each, 1 = at the limit.
#[derive(Default)]
struct LegCheck {
    prev: Option<[f64; 6]>,
    prev_v: Option<[f64; 6]>,
    worst: [f64; 3],
}

impl LegCheck {
    fn add(&mut self, rig: &StewartPlatform, pose: &Pose) {
        let ws = WorkspaceConfig::default();
        let legs = rig.inverse(pose);
        let (lo, hi) = (
            rig.leg_min_m() + ws.leg_margin_m,
            rig.leg_max_m() - ws.leg_margin_m,
        );
        let n = rig.neutral_leg_length_m();
        for (i, l) in legs.iter().enumerate() {
            let room = if *l >= n { hi - n } else { n - lo };
            self.worst[0] = self.worst[0].max((l - n).abs() / room);
            if let Some(p) = self.prev {
                let v = (l - p[i]) / DT;
                self.worst[1] = self.worst[1].max(v.abs() / ws.leg_velocity_max_mps);
                if let Some(pv) = self.prev_v {
                    let a = (v - pv[i]) / DT;
                    self.worst[2] = self.worst[2].max(a.abs() / ws.leg_acceleration_max_mps2);
                }
            }
        }
        let v = self
            .prev
            .map(|p| core::array::from_fn(|i| (legs[i] - p[i]) / DT));
        self.prev_v = v;
        self.prev = Some(legs);
    }
}

/// A ride of held segments: specific force and angular rate at up to the
/// plausibility bounds (`scale` of them), each held 0.1–2 s.
fn ride(seed: &[(u8, [f64; 6])], scale: f64) -> Vec<([f64; 3], [f64; 3])> {
    let b = PlausibilityConfig::default();
    let mut frames = Vec::new();
    for (len, v) in seed {
        let n = 5 + usize::from(*len) % 96;
        // Specific force: gravity plus a vector of magnitude up to the
        // bound less g (so |f| stays admissible).
        let fmax = (b.max_specific_force_mps2 - G) * scale;
        let f = [v[0] * fmax, v[1] * fmax, G + v[2] * fmax];
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        let f = if norm > b.max_specific_force_mps2 {
            f.map(|c| c * b.max_specific_force_mps2 / norm * 0.999)
        } else {
            f
        };
        let wmax = b.max_angular_rate_rad_s * scale / 3f64.sqrt();
        let w = [v[3] * wmax, v[4] * wmax, v[5] * wmax];
        for _ in 0..n {
            frames.push((f, w));
        }
    }
    frames
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Every leg of every frame within the workspace stage's length,
    /// velocity and acceleration limits, with specific force and rates up
    /// to the plausibility bounds (the supervisor's limits are looser).
    #[test]
    fn every_leg_stays_within_its_limits_on_random_rides(
        seed in proptest::collection::vec(
            (any::<u8>(), proptest::array::uniform6(-1.0f64..1.0)), 3..12),
        extreme in any::<bool>(),
    ) {
        let rig = rig();
        let mut w = washout(WashoutMode::Mpc);
        let mut check = LegCheck::default();
        let frames = ride(&seed, if extreme { 1.0 } else { 0.1 });
        for (f, r) in &frames {
            let o = w.step(f, r);
            check.add(&rig, &o.pose);
        }
        // And back to rest: the platform returns within the limits too.
        for _ in 0..150 {
            let o = w.step(&[0.0, 0.0, G], &[0.0; 3]);
            check.add(&rig, &o.pose);
        }
        let stats = w.mpc_stats().expect("mpc mode").clone();
        prop_assert!(check.worst[0] <= 1.0 + 1e-9, "length use {:?}", check.worst);
        prop_assert!(check.worst[1] <= 1.0 + 1e-6, "velocity use {:?}", check.worst);
        prop_assert!(check.worst[2] <= 1.02, "acceleration use {:?}", check.worst);
        // The plan itself, not only the leg limits behind it, did the work.
        prop_assert!(
            stats.fallbacks * 4 <= stats.solves,
            "{} fallbacks in {} solves", stats.fallbacks, stats.solves
        );
    }
}

/// A smooth ride that uses a good part of the workspace.
fn smooth(k: usize) -> ([f64; 3], [f64; 3]) {
    let t = k as f64 * DT;
    (
        [
            2.5 * (0.6 * t).sin(),
            2.0 * (0.45 * t).cos(),
            G + 0.8 * (1.3 * t).sin(),
        ],
        [
            0.15 * (0.9 * t).sin(),
            0.1 * (0.5 * t).cos(),
            0.3 * (0.35 * t).sin(),
        ],
    )
}

#[test]
fn an_injected_solver_failure_gets_the_classical_output_and_is_counted() {
    let rig = rig();
    let mut w = washout(WashoutMode::Mpc);
    let mut reference = washout(WashoutMode::Mpc);
    let mut check = LegCheck::default();
    let mut biggest_step: f64 = 0.0;
    let mut last = Pose::NEUTRAL;
    let mut differs = false;
    let mut before = 0;
    for k in 0..600 {
        if k == 200 {
            before = w.mpc_stats().expect("mpc").fallbacks;
            w.inject_mpc_failures(25);
        }
        if k == 225 {
            let now = w.mpc_stats().expect("mpc").fallbacks;
            assert_eq!(now - before, 25, "the injected failures are counted");
        }
        let (f, r) = smooth(k);
        let o = w.step(&f, &r);
        let o_ref = reference.step(&f, &r);
        if (200..225).contains(&k) {
            differs |= o.pose != o_ref.pose;
        }
        check.add(&rig, &o.pose);
        let step = o
            .pose
            .to_array()
            .iter()
            .zip(last.to_array())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        biggest_step = biggest_step.max(step);
        last = o.pose;
    }
    let s = w.mpc_stats().expect("mpc mode");
    assert_eq!(s.solves, 600);
    // A real failure forgets the warm start: a frame or two after the
    // injected ones may not converge either.
    assert!(s.fallbacks <= 25 + 3, "{} fallbacks", s.fallbacks);
    assert_eq!(reference.mpc_stats().expect("mpc").fallbacks, 0);
    assert!(differs, "the fallback frames are not the plan's");
    // No jump into or out of the classical frames: legs within their
    // velocity and acceleration limits, no pose step above 8 mm / 0.46°.
    assert!(check.worst.iter().all(|u| *u <= 1.02), "{:?}", check.worst);
    assert!(biggest_step < 0.008, "biggest step {biggest_step}");
}

#[test]
fn live_switches_between_the_modes_are_bumpless() {
    // fixed → mpc → fuzzy → mpc → fixed, every 200 frames, on a ride that
    // moves: no switch moves a leg faster or with more acceleration than
    // the workspace stage allows, and the pose steps at a switch no more
    // than the largest step within a mode.
    let rig = rig();
    let modes = [
        WashoutMode::Fixed,
        WashoutMode::Mpc,
        WashoutMode::Fuzzy,
        WashoutMode::Mpc,
        WashoutMode::Fixed,
    ];
    let mut w = washout(modes[0]);
    let mut check = LegCheck::default();
    let mut last = Pose::NEUTRAL;
    let (mut within, mut at_switch): (f64, f64) = (0.0, 0.0);
    for k in 0..1000 {
        if k % 200 == 0 && k > 0 {
            let mut fresh = washout(modes[k / 200]);
            fresh.continue_from(&w);
            w = fresh;
        }
        let (f, r) = smooth(k + 300);
        let o = w.step(&f, &r);
        check.add(&rig, &o.pose);
        let step = o
            .pose
            .to_array()
            .iter()
            .zip(last.to_array())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if k % 200 == 0 && k > 0 {
            at_switch = at_switch.max(step);
        } else if k > 0 {
            within = within.max(step);
        }
        last = o.pose;
    }
    assert!(check.worst.iter().all(|u| *u <= 1.02), "{:?}", check.worst);
    assert!(
        at_switch <= within * 1.5 + 1e-4,
        "step at a switch {at_switch} vs within a mode {within}"
    );
}

#[test]
fn the_mpc_output_depends_on_the_input_alone() {
    let mut a = washout(WashoutMode::Mpc);
    let mut b = washout(WashoutMode::Mpc);
    for k in 0..500 {
        let (f, r) = smooth(k);
        assert_eq!(a.step(&f, &r), b.step(&f, &r), "frame {k}");
    }
}
