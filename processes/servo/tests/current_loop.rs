//! Current loop: closed-loop bandwidth within 20 % of design, bounded
//! overshoot, decoupling at speed.

use crate::common;

use std::f64::consts::TAU;

use hexacue_common::config::servo::ServoConfig;
use hexacue_servo::OperationMode;

use common::enabled_axis;

/// A locked rotor (the leg carries 10⁹ kg): the current loop alone.
const LOCKED_KG: f64 = 1e9;

/// Closed-loop gain |i_q / i_q*| at `f_hz` by sine injection (first-harmonic
/// correlation over 10 periods after 10 periods of settling).
fn gain_at(cfg: &ServoConfig, f_hz: f64) -> f64 {
    let mut a = enabled_axis(cfg, OperationMode::Cst, 0.67);
    let dt = a.params().dt_s;
    let per = (1.0 / (f_hz * dt)).round() as usize;
    let n = 10 * per.max(1);
    let (mut s, mut c) = (0.0, 0.0);
    for k in 0..2 * n {
        let t = k as f64 * dt;
        a.set_target_current_a(0.5 * (TAU * f_hz * t).sin());
        a.step_isolated(LOCKED_KG, 0.0);
        if k >= n {
            // i_q is the state at the end of the substep.
            let te = t + dt;
            s += a.iq_a() * (TAU * f_hz * te).sin();
            c += a.iq_a() * (TAU * f_hz * te).cos();
        }
    }
    2.0 * s.hypot(c) / n as f64 / 0.5
}

/// −3 dB bandwidth by bisection on the measured gain.
fn measured_bandwidth_hz(cfg: &ServoConfig) -> f64 {
    let (mut lo, mut hi) = (50.0, 6000.0);
    let half_power = std::f64::consts::FRAC_1_SQRT_2;
    assert!(gain_at(cfg, lo) > half_power && gain_at(cfg, hi) < half_power);
    for _ in 0..14 {
        let mid = (lo * hi).sqrt();
        if gain_at(cfg, mid) > std::f64::consts::FRAC_1_SQRT_2 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

#[test]
fn closed_loop_bandwidth_is_within_20_percent_of_design() {
    // The default (1 kHz) and two other designs: the gain formula, not one
    // tuned number, must hold.
    for design in [500.0, 1000.0, 1500.0] {
        let mut cfg = ServoConfig::default();
        cfg.control.current_bandwidth_hz = design;
        let bw = measured_bandwidth_hz(&cfg);
        println!("current loop: design {design} Hz, measured −3 dB at {bw:.0} Hz");
        assert!(
            (bw - design).abs() < 0.2 * design,
            "design {design} Hz, measured {bw:.0} Hz"
        );
    }
}

#[test]
fn step_response_overshoot_is_bounded_and_settles() {
    let cfg = ServoConfig::default();
    let mut a = enabled_axis(&cfg, OperationMode::Cst, 0.67);
    let step = 2.0;
    let mut y = Vec::new();
    for _ in 0..800 {
        a.set_target_current_a(step);
        a.step_isolated(LOCKED_KG, 0.0);
        y.push(a.iq_a());
    }
    let dt = a.params().dt_s;
    let peak = y.iter().cloned().fold(f64::MIN, f64::max);
    let overshoot = (peak - step) / step;
    let t10 = y.iter().position(|&v| v > 0.1 * step).expect("rises") as f64 * dt;
    let t90 = y.iter().position(|&v| v > 0.9 * step).expect("rises") as f64 * dt;
    let settle = y
        .iter()
        .rposition(|&v| (v - step).abs() > 0.02 * step)
        .expect("moves") as f64
        * dt;
    println!(
        "current step {step} A: overshoot {:.1} %, rise 10–90 % {:.0} µs, 2 % settling {:.0} µs",
        overshoot * 100.0,
        (t90 - t10) * 1e6,
        settle * 1e6
    );
    assert!(overshoot < 0.10, "overshoot {overshoot}");
    // A first-order loop at 1 kHz rises in 2.2/ω = 350 µs; the delayed loop
    // a little faster, never slower.
    let rise = t90 - t10;
    assert!(
        rise > 0.5 * 2.2 / (TAU * 1000.0) && rise < 1.2 * 2.2 / (TAU * 1000.0),
        "{rise}"
    );
    assert!(settle < 2e-3, "settling {settle}");
    // No steady-state error (PI).
    assert!((y[y.len() - 1] - step).abs() < 1e-3);
}

#[test]
fn decoupling_keeps_id_near_zero_during_a_step_at_speed() {
    // Spin the motor to ≈ 2000 rpm in CSV, then switch to CST and step i_q.
    let cfg = ServoConfig::default();
    let mut a = enabled_axis(&cfg, OperationMode::Csv, 0.57);
    let k = a.params().k_rad_per_m;
    let v = 2000.0 * TAU / 60.0 / k;
    for _ in 0..1600 {
        a.set_target_velocity_mps(v);
        a.step_isolated(200.0, 0.0);
    }
    let w = a.motor_speed_rad_s();
    assert!((w * 60.0 / TAU - 2000.0).abs() < 50.0, "{}", w * 60.0 / TAU);
    let iq0 = a.iq_a();
    a.set_mode(OperationMode::Cst);
    let mut id_max: f64 = 0.0;
    let mut iq_end = 0.0;
    for _ in 0..320 {
        a.set_target_current_a(iq0 + 3.0);
        a.step_isolated(200.0, 0.0);
        id_max = id_max.max(a.id_a().abs());
        iq_end = a.iq_a();
    }
    println!(
        "step of 3 A at 2000 rpm: |i_d| ≤ {id_max:.3} A, at the end {:.4} A",
        a.id_a()
    );
    assert!((iq_end - (iq0 + 3.0)).abs() < 0.02, "{iq_end}");
    // The cross term ω_e·L_q·Δi_q would be 27 V on the d axis without
    // decoupling; with it only the one-sample delay leaks through.
    assert!(id_max < 0.1 * 3.0, "i_d {id_max}");
    assert!(a.id_a().abs() < 0.01, "i_d at the end {}", a.id_a());
}
