//! Washout behaviour through the public API: signs (ISO 8855), gravity,
//! tilt-rate limit, tuning ranges, reset, errors. These are properties of the
//! filters and the tuner (the paper's washout): the workspace stage behind
//! them is off here, except where a test says so (its own tests are in
//! `workspace.rs` and `tests/rides.rs`).

// Per-axis checks index parallel arrays (rate, scale, pose) by axis.
#![allow(clippy::needless_range_loop)]

use hexacue_common::config::kinematics::KinematicsConfig;
use hexacue_common::constants::{FRAME_PERIOD_S as DT, GRAVITY_MPS2 as G};
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutConfig, WashoutError, WashoutMode};
use proptest::prelude::*;

fn rig() -> StewartPlatform {
    StewartPlatform::new(&KinematicsConfig::default()).expect("default rig")
}

/// The filters and the tuner alone (workspace stage off).
fn washout(mode: WashoutMode) -> Washout {
    let mut cfg = WashoutConfig {
        mode,
        ..WashoutConfig::default()
    };
    cfg.workspace.enabled = false;
    Washout::new(&cfg, rig(), DT).expect("valid config")
}

/// The whole washout, workspace stage included.
fn full_washout(mode: WashoutMode) -> Washout {
    let cfg = WashoutConfig {
        mode,
        ..WashoutConfig::default()
    };
    Washout::new(&cfg, rig(), DT).expect("valid config")
}

const MODES: [WashoutMode; 2] = [WashoutMode::Fixed, WashoutMode::Fuzzy];

#[test]
fn at_rest_the_platform_stays_neutral_and_feels_gravity() {
    for mode in MODES {
        let mut w = washout(mode);
        for _ in 0..500 {
            let o = w.step(&[0.0, 0.0, G], &[0.0; 3]);
            assert!(
                o.pose.to_array().iter().all(|v| v.abs() < 1e-12),
                "{mode:?}: {:?}",
                o.pose
            );
            let f = o.platform_specific_force_mps2;
            assert!(
                f[0].abs() < 1e-12 && f[1].abs() < 1e-12 && (f[2] - G).abs() < 1e-12,
                "{f:?}"
            );
        }
    }
}

#[test]
fn forward_acceleration_surges_forward_and_pitches_nose_up() {
    for mode in MODES {
        let mut w = washout(mode);
        let first = w.step(&[1.0, 0.0, G], &[0.0; 3]);
        assert!(first.pose.x_m > 0.0, "{mode:?}: x {}", first.pose.x_m);
        let mut o = first;
        for _ in 0..100 {
            o = w.step(&[1.0, 0.0, G], &[0.0; 3]);
        }
        assert!(
            o.pose.pitch_rad < 0.0,
            "{mode:?}: pitch {}",
            o.pose.pitch_rad
        );
        // The tilt makes the rider feel the forward force; no side effects.
        assert!(o.platform_specific_force_mps2[0] > 0.0);
        assert_eq!(
            (o.pose.y_m, o.pose.roll_rad, o.pose.yaw_rad),
            (0.0, 0.0, 0.0)
        );
    }
}

#[test]
fn leftward_acceleration_sways_left_and_rolls_positive() {
    for mode in MODES {
        let mut w = washout(mode);
        let first = w.step(&[0.0, 1.0, G], &[0.0; 3]);
        assert!(first.pose.y_m > 0.0, "{mode:?}: y {}", first.pose.y_m);
        let mut o = first;
        for _ in 0..100 {
            o = w.step(&[0.0, 1.0, G], &[0.0; 3]);
        }
        assert!(o.pose.roll_rad > 0.0, "{mode:?}: roll {}", o.pose.roll_rad);
        assert!(o.platform_specific_force_mps2[1] > 0.0);
        assert_eq!(
            (o.pose.x_m, o.pose.pitch_rad, o.pose.yaw_rad),
            (0.0, 0.0, 0.0)
        );
    }
}

#[test]
fn upward_acceleration_heaves_up_without_tilt() {
    let mut w = washout(WashoutMode::Fuzzy);
    let o = w.step(&[0.0, 0.0, G + 1.0], &[0.0; 3]);
    assert!(o.pose.z_m > 0.0);
    assert_eq!((o.pose.roll_rad, o.pose.pitch_rad), (0.0, 0.0));
}

#[test]
fn angular_rates_turn_the_platform_the_same_way_then_wash_out() {
    for mode in MODES {
        let mut w = washout(mode);
        let rate = [0.2, -0.1, 0.3];
        let o = w.step(&[0.0, 0.0, G], &rate);
        let a = o.pose.to_array();
        for i in 0..3 {
            assert!(a[3 + i] * rate[i] > 0.0, "{mode:?} axis {i}: {}", a[3 + i]);
        }
        // A sustained rate leaves the first-order washout's steady angle
        // scale·rate/ω (fixed ω; in fuzzy mode ω ≥ its range minimum).
        let mut o = o;
        for _ in 0..3000 {
            o = w.step(&[0.0, 0.0, G], &rate);
        }
        let cfg = WashoutConfig::default();
        for i in 0..3 {
            let steady = cfg.rotational.scale[i] * rate[i] / o.tuning.w_hpf_theta_rad_s[i];
            let bound = cfg.rotational.scale[i] * rate[i].abs()
                / cfg.fuzzy.outputs.w_hpf_theta_rad_s.min[i];
            let got = o.pose.to_array()[3 + i];
            if mode == WashoutMode::Fixed {
                assert!((got - steady).abs() < 1e-9, "axis {i}: {got} vs {steady}");
            } else {
                assert!(
                    got * rate[i] > 0.0 && got.abs() <= bound,
                    "axis {i}: {got} (bound {bound})"
                );
            }
        }
        // Once the rate stops, the angle washes out to neutral.
        let mut o2 = o;
        for _ in 0..3000 {
            o2 = w.step(&[0.0, 0.0, G], &[0.0; 3]);
        }
        assert!(
            o2.pose.to_array()[3..].iter().all(|v| v.abs() < 1e-3),
            "{:?}",
            o2.pose
        );
    }
}

#[test]
fn fixed_mode_reports_the_configured_parameters_and_live_margins() {
    let cfg = WashoutConfig {
        mode: WashoutMode::Fixed,
        ..WashoutConfig::default()
    };
    let mut w = Washout::new(&cfg, rig(), DT).expect("valid");
    let mut o = w.step(&[0.0, 0.0, G], &[0.0; 3]);
    assert_eq!(o.tuning.dl, [1.0; 3]);
    for _ in 0..50 {
        o = w.step(&[2.0, 0.0, G], &[0.0; 3]);
    }
    let t = o.tuning;
    assert_eq!(t.w_hpf_d_rad_s, cfg.translational.omega_rad_s);
    assert_eq!(t.w_lpf_d_rad_s, cfg.tilt.omega_rad_s);
    assert_eq!(t.w_hpf_theta_rad_s, cfg.rotational.omega_rad_s);
    assert_eq!(t.k, cfg.translational.scale);
    assert_eq!(
        t.tilt_rate_limit_rad_s,
        cfg.tilt.rate_limit_deg_s.to_radians()
    );
    assert!(
        t.dl[0] < 1.0,
        "margin shrinks as the platform moves: {:?}",
        t.dl
    );
    assert!(
        t.al[1] < 1.0,
        "pitch margin shrinks with the tilt: {:?}",
        t.al
    );
    assert!(t.lfsf[0] > 1.0 && t.lfsf[1] == 0.0, "{:?}", t.lfsf);
}

#[test]
fn reset_returns_to_the_initial_state() {
    let mut w = washout(WashoutMode::Fuzzy);
    let mut fresh = w.clone();
    for k in 0..300 {
        w.step(&[(k as f64 * 0.1).sin(), 1.0, G + 0.5], &[0.1, 0.0, 0.2]);
    }
    w.reset();
    for k in 0..100 {
        let f = [(k as f64 * 0.3).cos(), 0.5, G];
        assert_eq!(w.step(&f, &[0.0; 3]), fresh.step(&f, &[0.0; 3]));
    }
}

#[test]
fn construction_errors_name_the_problem() {
    let mut cfg = WashoutConfig::default();
    cfg.tilt.zeta[1] = 0.0;
    let err = Washout::new(&cfg, rig(), DT).expect_err("bad zeta");
    assert!(err.to_string().contains("washout.tilt.zeta[1]"), "{err}");
    let mut cfg = WashoutConfig::default();
    cfg.fuzzy
        .rules
        .push("if DL_x is close then w_hpf_d_x is VB".into());
    let err = Washout::new(&cfg, rig(), DT).expect_err("bad rule");
    let msg = err.to_string();
    assert!(
        msg.contains("washout.fuzzy.rules[60]") && msg.contains("unknown set `close`"),
        "{msg}"
    );
    let err = Washout::new(&WashoutConfig::default(), rig(), 0.0).expect_err("bad dt");
    assert!(matches!(err, WashoutError::FramePeriod { .. }), "{err}");
}

/// Piecewise-constant random specific force (m/s²) and angular rate.
fn segments() -> impl Strategy<Value = Vec<([f64; 3], [f64; 3], usize)>> {
    proptest::collection::vec(
        (
            proptest::array::uniform3(-12.0f64..12.0),
            proptest::array::uniform3(-1.0f64..1.0),
            1usize..150,
        ),
        1..12,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Tilt (with no angular rate, roll and pitch are the tilt) never moves
    /// faster than the limit in force that frame; fuzzy parameters stay
    /// within their ranges.
    #[test]
    fn tilt_rate_never_exceeds_its_limit(segs in segments(), fuzzy in any::<bool>()) {
        let cfg = WashoutConfig::default();
        let mut w = washout(if fuzzy { WashoutMode::Fuzzy } else { WashoutMode::Fixed });
        let (mut roll, mut pitch) = (0.0, 0.0);
        let o = &cfg.fuzzy.outputs;
        for (f, _, n) in segs {
            for _ in 0..n {
                let out = w.step(&[f[0], f[1], G + f[2]], &[0.0; 3]);
                let lim = out.tuning.tilt_rate_limit_rad_s * DT * (1.0 + 1e-12);
                prop_assert!((out.pose.roll_rad - roll).abs() <= lim, "roll step {} > {}", out.pose.roll_rad - roll, lim);
                prop_assert!((out.pose.pitch_rad - pitch).abs() <= lim, "pitch step {} > {}", out.pose.pitch_rad - pitch, lim);
                roll = out.pose.roll_rad;
                pitch = out.pose.pitch_rad;
                let max_tilt = cfg.tilt.max_tilt_deg.to_radians() + 1e-12;
                prop_assert!(roll.abs() <= max_tilt && pitch.abs() <= max_tilt);
                prop_assert!(out.pose.is_finite());
                if fuzzy {
                    let t = out.tuning;
                    for i in 0..3 {
                        prop_assert!(t.w_hpf_d_rad_s[i] >= o.w_hpf_d_rad_s.min[i] && t.w_hpf_d_rad_s[i] <= o.w_hpf_d_rad_s.max[i]);
                        prop_assert!(t.w_hpf_theta_rad_s[i] >= o.w_hpf_theta_rad_s.min[i] && t.w_hpf_theta_rad_s[i] <= o.w_hpf_theta_rad_s.max[i]);
                        prop_assert!(t.k[i] >= o.k.min[i] && t.k[i] <= o.k.max[i]);
                    }
                    for i in 0..2 {
                        prop_assert!(t.w_lpf_d_rad_s[i] >= o.w_lpf_d_rad_s.min[i] && t.w_lpf_d_rad_s[i] <= o.w_lpf_d_rad_s.max[i]);
                    }
                    let r = &o.tilt_rate_limit_deg_s;
                    let deg = t.tilt_rate_limit_rad_s.to_degrees();
                    prop_assert!(deg >= r.min - 1e-9 && deg <= r.max + 1e-9);
                }
            }
        }
    }

    /// `prepare_next` (the washout process calls it after publishing a
    /// frame) only moves work: the outputs are bit for bit those of a
    /// washout that never calls it, also across a `continue_from` (a live
    /// parameter change) between a step and its `prepare_next`.
    #[test]
    fn preparing_the_next_frame_early_changes_nothing(
        segs in segments(),
        fuzzy in any::<bool>(),
        handover in 0usize..400,
    ) {
        let mode = if fuzzy { WashoutMode::Fuzzy } else { WashoutMode::Fixed };
        let (mut lazy, mut early) = (full_washout(mode), full_washout(mode));
        let mut n = 0;
        for (f, r, k) in segs {
            for _ in 0..k {
                let sf = [f[0], f[1], G + f[2]];
                let (a, b) = (lazy.step(&sf, &r), early.step(&sf, &r));
                prop_assert_eq!(a, b, "frame {}", n);
                early.prepare_next();
                early.prepare_next();
                if n == handover {
                    // A live change: `lazy` hands over before this frame's
                    // margins were computed, `early` after.
                    for w in [&mut lazy, &mut early] {
                        let mut next = full_washout(mode);
                        next.continue_from(w);
                        *w = next;
                    }
                }
                n += 1;
            }
        }
    }

    /// With rates as well, every output stays finite and every tuning
    /// input stays in its documented range (workspace stage on).
    #[test]
    fn outputs_stay_finite_and_inputs_normalised(segs in segments()) {
        let mut w = full_washout(WashoutMode::Fuzzy);
        for (f, r, n) in segs {
            for _ in 0..n {
                let out = w.step(&[f[0], f[1], G + f[2]], &r);
                prop_assert!(out.pose.is_finite());
                prop_assert!(out.platform_specific_force_mps2.iter().all(|v| v.is_finite()));
                for m in out.tuning.dl.iter().chain(&out.tuning.al) {
                    prop_assert!((0.0..=1.0).contains(m));
                }
                prop_assert!(out.tuning.lfsf.iter().all(|v| *v >= 0.0 && v.is_finite()));
            }
        }
    }
}

/// A live parameter change (`hexacue ctl set`) builds a new washout and
/// carries the states over: with the same parameters the ride goes on bit
/// for bit, and a mode switch mid-ride moves the pose no more in the
/// switching frame than the ride itself moves it per frame (bumpless).
#[test]
fn continue_from_carries_the_states_over_bumplessly() {
    let input = |k: usize| {
        let t = k as f64 * DT;
        (
            [1.5 * (0.7 * t).sin(), 0.8 * (0.4 * t).cos(), G],
            [0.05 * (0.3 * t).sin(), 0.0, 0.1],
        )
    };
    let mut reference = washout(WashoutMode::Fuzzy);
    let mut before = [0.0; 6];
    for k in 0..400 {
        let (f, w) = input(k);
        before = reference.step(&f, &w).pose.to_array();
    }
    let mut same = washout(WashoutMode::Fuzzy);
    same.continue_from(&reference);
    let mut fixed = washout(WashoutMode::Fixed);
    fixed.continue_from(&reference);
    let (mut ride_step, mut switch_step): (f64, f64) = (0.0, 0.0);
    let (mut prev_ref, mut prev_fixed) = (before, before);
    for k in 400..600 {
        let (f, w) = input(k);
        let r = reference.step(&f, &w);
        assert_eq!(r.pose, same.step(&f, &w).pose, "frame {k}: same parameters");
        let x = fixed.step(&f, &w).pose.to_array();
        let ra = r.pose.to_array();
        for i in 0..6 {
            ride_step = ride_step.max((ra[i] - prev_ref[i]).abs());
            if k == 400 {
                switch_step = switch_step.max((x[i] - prev_fixed[i]).abs());
            }
        }
        prev_ref = ra;
        prev_fixed = x;
    }
    assert!(ride_step > 0.0);
    assert!(
        switch_step <= 2.0 * ride_step,
        "the switch moved the pose by {switch_step}, the ride by at most {ride_step} per frame"
    );
}

/// With the workspace stage on, a live parameter change carries the leg
/// limits' state over too: the switching frame moves the pose no more than
/// the ride moves it per frame (a fresh leg limiter would brake the legs from
/// neutral and pull the pose toward it).
#[test]
fn continue_from_is_bumpless_with_the_workspace_stage() {
    let input = |k: usize| {
        let t = k as f64 * DT;
        (
            [2.5 * (0.5 * t).sin(), 1.5 * (0.3 * t).cos(), G],
            [0.1 * (0.4 * t).sin(), 0.05, 0.2],
        )
    };
    let mut reference = full_washout(WashoutMode::Fuzzy);
    let mut before = [0.0; 6];
    for k in 0..400 {
        let (f, w) = input(k);
        before = reference.step(&f, &w).pose.to_array();
    }
    assert!(
        before.iter().any(|v| v.abs() > 0.01),
        "the pose is away from neutral: {before:?}"
    );
    let mut fixed = full_washout(WashoutMode::Fixed);
    fixed.continue_from(&reference);
    let mut same = full_washout(WashoutMode::Fuzzy);
    same.continue_from(&reference);
    let (mut ride_step, mut switch_step): (f64, f64) = (0.0, 0.0);
    let mut prev_ref = before;
    for k in 400..500 {
        let (f, w) = input(k);
        let r = reference.step(&f, &w);
        let s = same.step(&f, &w);
        assert_eq!(r.pose, s.pose, "frame {k}: same parameters");
        assert_eq!(
            r.platform_specific_force_mps2,
            s.platform_specific_force_mps2
        );
        let ra = r.pose.to_array();
        for i in 0..6 {
            ride_step = ride_step.max((ra[i] - prev_ref[i]).abs());
        }
        prev_ref = ra;
        if k == 400 {
            let x = fixed.step(&f, &w).pose.to_array();
            for i in 0..6 {
                switch_step = switch_step.max((x[i] - before[i]).abs());
            }
        }
    }
    assert!(
        switch_step <= 2.0 * ride_step,
        "the switch moved the pose by {switch_step}, the ride by at most {ride_step} per frame"
    );
}
