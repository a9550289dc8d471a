//! The adaptive substep choice against a fine fixed-step reference (the
//! figure6 ride and stiff low-speed manoeuvres through the 1–2 m/s blend),
//! and determinism: the same state and input give bit-identical results.

use hexacue_common::config::dynamics::DynamicsConfig;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::{DriverInput, VehicleMotion};
use hexacue_dynamics::{Bicycle, BicycleState, RidePhase};
use hexacue_test_support::rides;

fn figure6() -> Vec<DriverInput> {
    rides::figure6_inputs(60.0)
}

/// Pull away from rest at full lock (45°) with a hard push, hold the lock
/// through the stiff low-speed range to ≈ 3.4 m/s, then brake hard, still
/// at full lock. The turn asks for more than the tyres give: they slide,
/// the sideslip passes 30° and the bicycle capsizes at 1.36 s, then slides
/// to a stop (the fallen branch).
fn pull_away_at_full_lock() -> Vec<DriverInput> {
    let keys = [
        (0.0, 0.0, 0.0, 0.0),
        (0.2, 0.8, 120.0, 0.0),
        (1.5, 0.8, 120.0, 0.0),
        (1.6, 0.8, 0.0, 1.0),
        (4.0, 0.8, 0.0, 1.0),
    ];
    rides::keyframed(&keys, 200)
}

fn with_cap(max_substep_s: f64) -> DynamicsConfig {
    let mut cfg = DynamicsConfig::default();
    cfg.integrator.max_substep_s = max_substep_s;
    cfg
}

/// Largest differences over a ride: (position m, heading rad, speed m/s,
/// yaw rate rad/s, lean rad, specific force m/s², angular velocity rad/s),
/// plus the substeps per frame (most, mean).
#[derive(Debug, Default)]
struct Deviation {
    position: f64,
    heading: f64,
    speed: f64,
    yaw_rate: f64,
    lean: f64,
    force: f64,
    rate: f64,
    most_substeps: u32,
    mean_substeps: f64,
}

fn compare(cfg: &DynamicsConfig, reference: &DynamicsConfig, inputs: &[DriverInput]) -> Deviation {
    let mut a = Bicycle::new(cfg).expect("valid config");
    let mut b = Bicycle::new(reference).expect("valid config");
    let mut d = Deviation::default();
    let mut total = 0u64;
    let diff = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    for i in inputs {
        let (ma, mb) = (a.step(i, FRAME_PERIOD_S), b.step(i, FRAME_PERIOD_S));
        let (sa, sb) = (a.state(), b.state());
        d.position = d.position.max(diff(&sa.position_m, &sb.position_m));
        d.heading = d.heading.max((sa.heading_rad - sb.heading_rad).abs());
        d.speed = d.speed.max((sa.speed_mps - sb.speed_mps).abs());
        d.yaw_rate = d
            .yaw_rate
            .max((sa.yaw_rate_rad_s - sb.yaw_rate_rad_s).abs());
        d.lean = d.lean.max((sa.lean_rad - sb.lean_rad).abs());
        d.force = d
            .force
            .max(diff(&ma.specific_force_mps2, &mb.specific_force_mps2));
        d.rate = d
            .rate
            .max(diff(&ma.angular_velocity_rad_s, &mb.angular_velocity_rad_s));
        d.most_substeps = d.most_substeps.max(a.substeps());
        total += u64::from(a.substeps());
    }
    d.mean_substeps = total as f64 / inputs.len() as f64;
    d
}

/// Bounds on a [`Deviation`]: position, heading, speed, yaw rate, lean,
/// specific force, angular velocity.
type Bounds = [f64; 7];

#[test]
fn adaptive_substeps_follow_a_fine_reference() {
    // Reference: 256 fixed substeps per frame (78 µs, |h·λ| ≤ 0.02). The
    // bounds are ≈ 2–10× the deviations measured with the defaults
    // (docs/dynamics.md); the largest, on figure6, is the one-substep frames'
    // response of the 12 ms yaw mode to the per-frame steps of a steering ramp.
    let reference = with_cap(FRAME_PERIOD_S / 256.0);
    let rides: [(&str, Vec<DriverInput>, Bounds); 2] = [
        (
            "figure6",
            figure6(),
            [2e-3, 1e-4, 2e-5, 3e-3, 2e-5, 0.03, 3e-3],
        ),
        (
            // Until the capsize: the fallen bicycle's lean meets its stop a
            // frame earlier or later, and a stop is no test of accuracy.
            "pull away at full lock",
            pull_away_at_full_lock().into_iter().take(65).collect(),
            [1e-4, 1e-4, 5e-5, 1e-3, 3e-5, 0.03, 1e-3],
        ),
    ];
    for (name, inputs, bound) in rides {
        let d = compare(&DynamicsConfig::default(), &reference, &inputs);
        // The former fixed 10 substeps per frame, for scale.
        let ten = compare(&with_cap(0.002), &reference, &inputs);
        eprintln!("{name}: adaptive {d:?}\n{name}: 10 fixed {ten:?}");
        let got = [
            d.position, d.heading, d.speed, d.yaw_rate, d.lean, d.force, d.rate,
        ];
        let what = [
            "position m",
            "heading rad",
            "speed m/s",
            "yaw rate rad/s",
            "lean rad",
            "specific force m/s²",
            "angular velocity rad/s",
        ];
        for ((g, b), w) in got.iter().zip(bound).zip(what) {
            eprintln!("{name}: {w} deviates by {g:.2e} (bound {b:.0e})");
        }
        for ((g, b), w) in got.iter().zip(bound).zip(what) {
            assert!(*g < b, "{name}: {w} deviates by {g} (bound {b})");
        }
        assert!(d.most_substeps <= 3, "{name}: {} substeps", d.most_substeps);
    }
    // Cruising, figure6 takes one substep per frame most of the time; below
    // 2.57 m/s (pulling away, braking to a stop) three.
    let d = compare(&DynamicsConfig::default(), &reference, &figure6());
    assert!(d.mean_substeps < 1.8, "mean {} substeps", d.mean_substeps);
}

#[test]
fn a_tighter_stability_factor_converges_to_the_reference() {
    // Same ride, factor 2 → 0.5 → 0.125: the deviation falls (RK4 accuracy
    // of the tyre modes), so the test above measures integration error.
    // The first 1.2 s: the capsize's switch to the fallen branch is not
    // smooth, so RK4's order shows before it.
    let reference = with_cap(FRAME_PERIOD_S / 256.0);
    let inputs: Vec<DriverInput> = pull_away_at_full_lock().into_iter().take(60).collect();
    let yaw: Vec<f64> = [2.0, 0.5, 0.125]
        .iter()
        .map(|&c| {
            let mut cfg = DynamicsConfig::default();
            cfg.integrator.stability_factor = c;
            compare(&cfg, &reference, &inputs).yaw_rate
        })
        .collect();
    eprintln!("pull away: yaw-rate deviation at factors 2, 0.5, 0.125: {yaw:?}");
    assert!(yaw[0] > 10.0 * yaw[1] && yaw[1] > 10.0 * yaw[2], "{yaw:?}");
}

fn bits(m: &VehicleMotion, s: &BicycleState) -> Vec<u64> {
    m.specific_force_mps2
        .iter()
        .chain(&m.angular_velocity_rad_s)
        .chain(&m.position_m)
        .chain(&m.attitude_rad)
        .chain([
            &m.speed_mps,
            &s.heading_rad,
            &s.speed_mps,
            &s.lateral_velocity_mps,
            &s.yaw_rate_rad_s,
            &s.lean_rad,
            &s.lean_rate_rad_s,
            &s.distance_m,
        ])
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn same_state_and_input_give_bit_identical_results() {
    let cfg = DynamicsConfig::default();
    let mut inputs = figure6();
    inputs.extend(pull_away_at_full_lock());
    // A fresh bicycle, the same after reset, and a copy that joins half way.
    let mut a = Bicycle::new(&cfg).expect("valid config");
    let run = |b: &mut Bicycle| -> Vec<Vec<u64>> {
        inputs
            .iter()
            .map(|i| {
                let m = b.step(i, FRAME_PERIOD_S);
                bits(&m, b.state())
            })
            .collect()
    };
    let first = run(&mut a);
    a.reset();
    assert_eq!(run(&mut a), first, "reset and ride again");
    let mut b = Bicycle::new(&cfg).expect("valid config");
    assert_eq!(run(&mut b), first, "another bicycle");

    // A ridden bicycle put into the same state by set_state (which rides on)
    // continues identically: no hidden history.
    let mut a = Bicycle::new(&cfg).expect("valid config");
    let mut checked = 0;
    for (k, i) in inputs.iter().enumerate() {
        let riding = a.status().phase == RidePhase::Riding;
        if riding && a.state().speed_mps > 0.1 && k % 97 == 0 {
            let mut c = Bicycle::new(&cfg).expect("valid config");
            c.set_state(*a.state());
            let (mc, ma) = (c.step(i, FRAME_PERIOD_S), a.step(i, FRAME_PERIOD_S));
            assert_eq!(bits(&mc, c.state()), bits(&ma, a.state()), "frame {k}");
            assert_eq!(c.substeps(), a.substeps());
            checked += 1;
        } else {
            a.step(i, FRAME_PERIOD_S);
        }
    }
    assert!(checked > 10, "{checked} frames checked");
}

#[test]
fn at_rest_no_substep_is_needed_and_nothing_changes() {
    let mut b = Bicycle::new(&DynamicsConfig::default()).expect("valid config");
    let hold = DriverInput {
        steer_rad: 0.5,
        pedal_torque_nm: 0.0,
        brake: 1.0,
    };
    let m0 = b.step(&hold, FRAME_PERIOD_S);
    assert_eq!(b.substeps(), 0);
    let s0 = *b.state();
    for _ in 0..10 {
        assert_eq!(
            bits(&b.step(&hold, FRAME_PERIOD_S), b.state()),
            bits(&m0, &s0)
        );
    }
    // Pushing off: the derivative is no longer zero, so RK4 runs, in 3
    // substeps below 2.57 m/s (the slips referred to 2 m/s).
    b.step(
        &DriverInput {
            pedal_torque_nm: 30.0,
            brake: 0.0,
            ..hold
        },
        FRAME_PERIOD_S,
    );
    assert_eq!(b.substeps(), 3);
    assert!(b.state().speed_mps > 0.0);
}
