//! The built-in scenarios of the stack through the default washout and the
//! default rig, in both modes: no leg comes within the supervisor's margin of
//! its length limit or goes past the supervisor's velocity and acceleration
//! limits (so the supervisor never has to step in), and on the bicycle ride the
//! fuzzy tuning moves smoothly. The bicycle ride (`builtin:figure6`) runs
//! through the real bicycle dynamics.

// Per-field checks index parallel arrays (change, bound, name) by field.
#![allow(clippy::needless_range_loop)]

use crate::common;

use common::{leg_gap, LegRates};
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S as DT;
use hexacue_dynamics::Bicycle;
use hexacue_input::{Scenario, ScenarioFrame};
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Tuning, Washout, WashoutMode};

/// Names of the flattened [`Tuning`] fields checked for smoothness.
const TUNED: [&str; 18] = [
    "DL_x",
    "DL_y",
    "DL_z",
    "AL_roll",
    "AL_pitch",
    "AL_yaw",
    "w_hpf_d_x",
    "w_hpf_d_y",
    "w_hpf_d_z",
    "w_lpf_d_x",
    "w_lpf_d_y",
    "w_hpf_theta_x",
    "w_hpf_theta_y",
    "w_hpf_theta_z",
    "k_x",
    "k_y",
    "k_z",
    "tilt_rate_limit",
];
/// The first six of [`TUNED`] are margins (inputs), the rest outputs.
const N_MARGINS: usize = 6;

/// The margins and the tuned parameters, in [`TUNED`] order (tilt rate in
/// rad/s).
fn flatten(t: &Tuning) -> [f64; 18] {
    let mut v = [0.0; 18];
    let parts: [&[f64]; 7] = [
        &t.dl,
        &t.al,
        &t.w_hpf_d_rad_s,
        &t.w_lpf_d_rad_s,
        &t.w_hpf_theta_rad_s,
        &t.k,
        &[t.tilt_rate_limit_rad_s],
    ];
    let mut at = 0;
    for p in parts {
        v[at..at + p.len()].copy_from_slice(p);
        at += p.len();
    }
    v
}

struct Run {
    /// Smallest leg gap, m.
    gap: f64,
    /// Peak |pose| per axis.
    peak: [f64; 6],
    rates: LegRates,
    /// Largest per-frame change of each [`TUNED`] field.
    max_step: [f64; 18],
    /// Time of each largest change, s.
    max_step_at: [f64; 18],
}

/// Run `name` for its duration with the stack's default config.
fn run(name: &str, mode: WashoutMode) -> Run {
    let mut cfg = Config::default();
    cfg.washout.mode = mode;
    let rig = StewartPlatform::new(&cfg.kinematics).expect("default rig");
    let mut washout = Washout::new(&cfg.washout, rig.clone(), DT).expect("default washout");
    let mut bike = Bicycle::new(&cfg.dynamics).expect("default bicycle");
    let scenario = Scenario::builtin(name, &cfg).expect("built-in scenario");
    let mut r = Run {
        gap: f64::INFINITY,
        peak: [0.0; 6],
        rates: LegRates::default(),
        max_step: [0.0; 18],
        max_step_at: [0.0; 18],
    };
    let mut prev: Option<[f64; 18]> = None;
    for k in 0..(scenario.duration_s() / DT).round() as usize {
        let t = k as f64 * DT;
        let motion = match scenario.sample(t) {
            ScenarioFrame::Driver(input) => bike.step(&input, DT),
            ScenarioFrame::Motion(m) => m,
        };
        let out = washout.step(&motion.specific_force_mps2, &motion.angular_velocity_rad_s);
        r.gap = r.gap.min(leg_gap(&rig, &out.pose));
        r.rates.push(rig.inverse(&out.pose));
        for (p, v) in r.peak.iter_mut().zip(out.pose.to_array()) {
            *p = p.max(v.abs());
        }
        let now = flatten(&out.tuning);
        if let Some(p) = prev {
            for i in 0..18 {
                let d = (now[i] - p[i]).abs();
                if d > r.max_step[i] {
                    r.max_step[i] = d;
                    r.max_step_at[i] = t;
                }
            }
        }
        prev = Some(now);
    }
    r
}

#[test]
fn builtin_scenarios_keep_every_leg_inside_the_supervisor_limits() {
    let sup = Config::default().graph.supervisor;
    for name in ["figure6", "sine", "step"] {
        for mode in [WashoutMode::Fixed, WashoutMode::Fuzzy] {
            let r = run(name, mode);
            println!(
                "builtin:{name} {mode:?}: min leg gap {:.1} mm; peak |x y z| {:.0} {:.0} {:.0} mm, |roll pitch yaw| {:.1} {:.1} {:.1}°; peak leg velocity {:.3} m/s, acceleration {:.2} m/s²",
                r.gap * 1e3,
                r.peak[0] * 1e3,
                r.peak[1] * 1e3,
                r.peak[2] * 1e3,
                r.peak[3].to_degrees(),
                r.peak[4].to_degrees(),
                r.peak[5].to_degrees(),
                r.rates.peak_velocity_mps,
                r.rates.peak_acceleration_mps2,
            );
            assert!(
                r.gap > sup.leg_margin_m,
                "builtin:{name} {mode:?}: a leg came within {:.1} mm of its limit (supervisor margin {} mm)",
                r.gap * 1e3,
                sup.leg_margin_m * 1e3
            );
            assert!(
                r.rates.peak_velocity_mps <= sup.leg_velocity_max_mps,
                "builtin:{name} {mode:?}: leg velocity {} m/s",
                r.rates.peak_velocity_mps
            );
            assert!(
                r.rates.peak_acceleration_mps2 <= sup.leg_acceleration_max_mps2,
                "builtin:{name} {mode:?}: leg acceleration {} m/s²",
                r.rates.peak_acceleration_mps2
            );
        }
    }
}

/// Regression for the margin jump at a zero crossing (DL_x 0.478 → 0.784 and
/// ω_HPFD,x 3.47 → 1.79 rad/s in one frame at t = 24.20 s of this ride;
/// AL_pitch 0.93 → 0.57 at 17.84 s). At the supervisor's 0.4 m/s leg limit a
/// joint moves ≤ 8 mm per frame, ≈ 5 % of the ≈ 0.17 m single-axis strokes,
/// so a margin may change by at most 0.05 per frame. The steepest default
/// margin-to-output map (DL N → VN onto ω_HPFD B → VB) has a slope of 2
/// output ranges per unit margin, so a margin-driven parameter may change by
/// at most 10 % of its range per frame. The LFSF-driven ones (K, tilt rate)
/// are smoothed by the LFSF low-pass and are held to the same 10 % here.
#[test]
fn figure6_fuzzy_tuning_changes_smoothly_frame_to_frame() {
    let o = Config::default().washout.fuzzy.outputs;
    let mut range = [0.0; 18];
    for i in 0..3 {
        range[6 + i] = o.w_hpf_d_rad_s.max[i] - o.w_hpf_d_rad_s.min[i];
        range[11 + i] = o.w_hpf_theta_rad_s.max[i] - o.w_hpf_theta_rad_s.min[i];
        range[14 + i] = o.k.max[i] - o.k.min[i];
    }
    for i in 0..2 {
        range[9 + i] = o.w_lpf_d_rad_s.max[i] - o.w_lpf_d_rad_s.min[i];
    }
    let t = &o.tilt_rate_limit_deg_s;
    range[17] = (t.max - t.min).to_radians();
    let r = run("figure6", WashoutMode::Fuzzy);
    for i in 0..18 {
        let name = TUNED[i];
        let (bound, unit) = if i < N_MARGINS {
            (0.05, String::new())
        } else {
            (
                0.1 * range[i],
                format!(" (10 % of the range {:.3})", range[i]),
            )
        };
        println!(
            "figure6 fuzzy: largest per-frame change of {name}: {:.4} at t = {:.2} s, bound {bound:.4}{unit}",
            r.max_step[i], r.max_step_at[i]
        );
        assert!(
            r.max_step[i] <= bound,
            "{name} changed by {} in one frame at t = {:.2} s (bound {bound}{unit})",
            r.max_step[i],
            r.max_step_at[i]
        );
    }
}
