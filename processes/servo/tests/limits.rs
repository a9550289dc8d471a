//! Voltage saturation above the base speed; end stops reached only with the
//! software limits disabled, and then the end-of-stroke fault.

use crate::common;

use std::f64::consts::{PI, SQRT_2};

use hexacue_common::config::servo::ServoConfig;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::Pose;
use hexacue_servo::{DriveFault, DriveState, OperationMode, ServoAxis};

use common::{enabled_axis, rig};

/// Base speed for q current `iq` at bus voltage `v_bus`, from the config
/// alone: the speed where `(R·i + p·ψ·ω)² + (p·L_q·i·ω)² = (V_bus/√3)²`.
fn analytic_base_speed_rad_s(cfg: &ServoConfig, iq: f64, v_bus: f64) -> f64 {
    let m = &cfg.motor;
    let p = f64::from(m.pole_pairs);
    let ke = m.torque_constant_nm_per_arms / SQRT_2 / 1.5; // p·ψ
    let lq = m.electrical_time_constant_s * m.phase_resistance_ohm * m.saliency_lq_over_ld;
    let (ri, x) = (m.phase_resistance_ohm * iq, p * lq * iq);
    let v = v_bus / 3f64.sqrt();
    let (a, b, c) = (ke * ke + x * x, 2.0 * ri * ke, ri * ri - v * v);
    (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
}

#[test]
fn voltage_saturation_appears_above_the_base_speed() {
    // Full torque (peak current) from standstill on a leg carrying 200 kg,
    // starting at the short end of the stroke.
    let cfg = ServoConfig::default();
    let rig = rig();
    let mut a = enabled_axis(&cfg, OperationMode::Cst, rig.leg_min_m());
    let i_max = a.params().i_max_a;
    let rpm = |w: f64| w * 30.0 / PI;
    let mut onset: Option<(f64, f64)> = None;
    let mut iq_at_125 = None;
    let mut max_unsat_speed: f64 = 0.0;
    // The full-current step itself saturates the voltage for a moment
    // (L·di/dt); the steady-state limit counts once the current has settled.
    let mut settled = false;
    for _ in 0..16_000 {
        a.set_target_current_a(i_max);
        a.step_isolated(200.0, 0.0);
        let w = a.motor_speed_rad_s();
        settled |= (a.iq_a() - i_max).abs() < 0.01 * i_max;
        if !settled {
            continue;
        }
        if a.voltage_saturated() {
            onset.get_or_insert((w, a.dc_bus_v()));
        } else if onset.is_none() {
            max_unsat_speed = max_unsat_speed.max(w);
        }
        if let Some((w0, _)) = onset {
            if iq_at_125.is_none() && w > 1.25 * w0 {
                iq_at_125 = Some(a.iq_a());
                break;
            }
        }
    }
    let (w0, v_bus) = onset.expect("the voltage limit must be reached");
    let expect = analytic_base_speed_rad_s(&cfg, i_max, v_bus);
    let iq125 = iq_at_125.expect("accelerates beyond the base speed");
    println!(
        "peak current {i_max:.2} A: saturation from {:.0} rpm (analytic base speed {:.0} rpm at {v_bus:.0} V bus); \
         at 1.25× that speed iq = {iq125:.2} A",
        rpm(w0),
        rpm(expect)
    );
    assert!(
        (w0 - expect).abs() < 0.05 * expect,
        "{} vs {} rpm",
        rpm(w0),
        rpm(expect)
    );
    // Below the base speed the current loop has voltage to spare…
    assert!(max_unsat_speed > 0.9 * expect);
    // …above it the motor cannot hold the current (and the torque) any more.
    assert!(iq125 < 0.9 * i_max, "iq {iq125} of {i_max}");
    assert_eq!(a.state(), DriveState::OperationEnabled);
}

/// A single leg (gravity share 338 N, 140 kg) commanded from 20 mm below its
/// upper software limit to 30 mm beyond it at `speed` m/s. Returns the axis
/// and the largest leg length reached.
fn overrun(software_limits: bool, speed: f64) -> (ServoAxis, f64) {
    let mut cfg = ServoConfig::default();
    cfg.faults.software_limits_enabled = software_limits;
    let rig = rig();
    let top = rig.leg_max_m();
    let mut a = enabled_axis(&cfg, OperationMode::Csp, top - 0.02);
    let mut sp = top - 0.02;
    let mut x_max: f64 = 0.0;
    for _ in 0..200 {
        sp = (sp + speed * FRAME_PERIOD_S).min(top + 0.03);
        a.set_target_position_m(sp);
        for _ in 0..320 {
            a.step_isolated(140.0, 338.0);
            x_max = x_max.max(a.position_m());
        }
    }
    (a, x_max)
}

#[test]
fn software_limits_keep_the_leg_off_the_switch() {
    let (a, x_max) = overrun(true, 0.1);
    let top = rig().leg_max_m();
    println!(
        "limits on: reached {:.3} mm past the software limit",
        (x_max - top) * 1e3
    );
    assert_eq!(a.fault(), None);
    assert_eq!(a.state(), DriveState::OperationEnabled);
    assert!(x_max < top + 1e-4, "{x_max}");
    assert_eq!(a.limit_switches(), (false, false));
    // The clamp shows as "internal limit active" in the statusword.
    assert_ne!(a.statusword() & 0x0800, 0);
}

#[test]
fn without_software_limits_the_end_stop_is_hit_and_faults() {
    let p_top = rig().leg_max_m();
    for speed in [0.1, 0.4] {
        let (a, x_max) = overrun(false, speed);
        let (switch, stop) = (a.params().switch_m.1, a.params().stop_m.1);
        println!(
            "limits off at {speed} m/s: fault {:?} ({:#06x}), reached {:.2} mm past the software limit \
             (switch at {:.0} mm, hard stop at {:.0} mm), state {}",
            a.fault(),
            a.fault_code(),
            (x_max - p_top) * 1e3,
            (switch - p_top) * 1e3,
            (stop - p_top) * 1e3,
            a.state().name()
        );
        assert_eq!(a.fault(), Some(DriveFault::EndOfStroke));
        assert_eq!(a.fault_code(), 0x8612);
        assert_eq!(a.state(), DriveState::Fault);
        assert!(a.brake_engaged());
        assert!(x_max > switch);
        // The stiff stop holds it within a few mm.
        assert!(x_max < stop + 3e-3, "{x_max}");
        if speed > 0.3 {
            assert!(x_max > stop, "at {speed} m/s the hard stop must be reached");
        }
    }
}

#[test]
fn coupled_rig_overrun_faults_only_without_software_limits() {
    // Heave 200 mm up: beyond the workspace (≈ +130 mm) for every leg.
    for software_limits in [true, false] {
        let mut cfg = ServoConfig::default();
        cfg.faults.software_limits_enabled = software_limits;
        let (mut d, rig) = common::drives_at_neutral(&cfg, 5);
        for k in 1..=100 {
            let z = 0.2 * (k as f64 / 100.0);
            d.step_frame(
                Some(&rig.inverse(&Pose {
                    z_m: z,
                    ..Pose::NEUTRAL
                })),
                FRAME_PERIOD_S,
            );
        }
        let fb = d.step_frame(
            Some(&rig.inverse(&Pose {
                z_m: 0.2,
                ..Pose::NEUTRAL
            })),
            FRAME_PERIOD_S,
        );
        println!(
            "coupled, software limits {software_limits}: fault codes {:x?}",
            fb.fault_code
        );
        if software_limits {
            assert_eq!(fb.fault_code, [0; 6]);
            assert!(d.all_enabled());
            assert!(d
                .actual_legs_m()
                .iter()
                .all(|&l| l <= rig.leg_max_m() + 1e-4));
        } else {
            assert!(
                fb.fault_code.contains(&DriveFault::EndOfStroke.code()),
                "{:x?}",
                fb.fault_code
            );
            assert!((0..6).all(|i| d.axis(i).brake_engaged()));
        }
    }
}
