//! Faults: command timeout → quick stop → hold on the brake; overcurrent,
//! I²t, following error, DC bus; per-axis reason codes; group stop; reset.

use crate::common;

use hexacue_common::config::servo::ServoConfig;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::Pose;
use hexacue_servo::{DriveFault, DriveState, OperationMode, ServoDrives};

use common::{drives_at_neutral, enabled_axis, hold};

/// Heave at 1 Hz, ±20 mm, frame `k`.
fn heave(k: usize) -> Pose {
    let t = k as f64 * FRAME_PERIOD_S;
    Pose {
        z_m: 0.02 * (std::f64::consts::TAU * t).sin(),
        ..Pose::NEUTRAL
    }
}

/// Per-substep leg speeds of axis 0 while `frames` frames run with no
/// setpoint, plus the frame in which each axis faulted.
fn run_without_setpoints(d: &mut ServoDrives, frames: usize) -> (Vec<f64>, [Option<usize>; 6]) {
    let dt = d.substep_s();
    let mut v = Vec::new();
    let mut fault_frame = [None; 6];
    for f in 0..frames {
        for _ in 0..320 {
            d.advance(dt);
            v.push(d.axis(0).velocity_mps());
        }
        for (i, ff) in fault_frame.iter_mut().enumerate() {
            if ff.is_none() && d.axis(i).fault().is_some() {
                *ff = Some(f);
            }
        }
    }
    (v, fault_frame)
}

#[test]
fn command_timeout_quick_stops_within_the_deceleration_and_holds_on_the_brake() {
    let cfg = ServoConfig::default();
    let (mut d, rig) = drives_at_neutral(&cfg, 5);
    // Ride until the legs move fast (t = 2.0 s: heave passing neutral upwards).
    for k in 0..100 {
        d.step_frame(Some(&rig.inverse(&heave(k))), FRAME_PERIOD_S);
    }
    let v0 = d.axis(0).velocity_mps();
    assert!(v0 > 0.08, "moving: {v0}");
    let a_qs = cfg.faults.quick_stop_decel_mps2;
    let (v, fault_frame) = run_without_setpoints(&mut d, 100);
    let n = cfg.faults.command_timeout_frames as usize;
    // Trips in the n-th frame without a setpoint (index n − 1), all axes.
    for (i, ff) in fault_frame.iter().enumerate() {
        assert_eq!(*ff, Some(n - 1), "axis {i}");
        assert_eq!(d.axis(i).fault(), Some(DriveFault::CommandTimeout));
        assert_eq!(d.feedback().fault_code[i], 0x8130);
        assert_eq!(d.axis(i).state(), DriveState::Fault);
        assert!(d.axis(i).brake_engaged());
    }
    // Deceleration: the largest over any 2 ms window, and the stopping time.
    let dt = d.substep_s();
    let w = 32;
    let peak_decel = v
        .windows(w + 1)
        .map(|s| (s[0] - s[w]) / (w as f64 * dt))
        .fold(f64::MIN, f64::max);
    let stop_idx = v.iter().position(|x| x.abs() < 1e-3).expect("stops");
    let t_stop = stop_idx as f64 * dt;
    println!(
        "timeout at {v0:.3} m/s: stopped after {:.0} ms (v0/a = {:.0} ms), peak deceleration {peak_decel:.2} m/s² (set {a_qs} m/s²)",
        t_stop * 1e3,
        v0 / a_qs * 1e3
    );
    assert!(peak_decel < 1.15 * a_qs, "decel {peak_decel}");
    // Never faster than the ramp (the first missed setpoint already starts
    // the deceleration), not much slower either.
    assert!(
        t_stop > 0.9 * v0 / a_qs && t_stop < v0 / a_qs + 0.05,
        "{t_stop}"
    );
    // Held on the brakes: 2 s later nothing moved.
    let legs = d.actual_legs_m();
    d.advance(2.0);
    for (i, l) in legs.iter().enumerate() {
        assert!((d.actual_legs_m()[i] - l).abs() < 5e-5, "axis {i} drifted");
        assert_eq!(d.axis(i).iq_a(), 0.0);
    }
}

#[test]
fn a_late_setpoint_coasts_and_resumes_without_fault() {
    let cfg = ServoConfig::default();
    let (mut d, rig) = drives_at_neutral(&cfg, 5);
    for k in 0..100 {
        // Frames 60, 61 (two in a row) and 80 never arrive.
        let sp = rig.inverse(&heave(k));
        let missing = matches!(k, 60 | 61 | 80);
        d.step_frame((!missing).then_some(&sp), FRAME_PERIOD_S);
        assert!(d.all_enabled(), "frame {k}");
    }
    let fb = d.step_frame(Some(&rig.inverse(&heave(100))), FRAME_PERIOD_S);
    assert_eq!(fb.fault_code, [0; 6]);
    // Back on track.
    assert!(
        fb.following_error_m.iter().all(|e| e.abs() < 1e-4),
        "{:?}",
        fb.following_error_m
    );
}

#[test]
fn overcurrent_trips_at_once_and_drops_onto_the_brake() {
    let cfg = ServoConfig::default();
    let (mut d, rig) = drives_at_neutral(&cfg, 10);
    d.axis_mut(3).inject_current_spike_a(20.0);
    let fb = d.step_frame(Some(&rig.inverse(&Pose::NEUTRAL)), FRAME_PERIOD_S);
    assert_eq!(d.axis(3).fault(), Some(DriveFault::Overcurrent));
    assert_eq!(fb.fault_code[3], 0x2320);
    assert_eq!(d.axis(3).state(), DriveState::Fault);
    assert!(d.axis(3).brake_engaged());
    // The others: no fault of their own, but stopped (group stop) onto
    // their brakes in switch on disabled.
    d.advance(0.5);
    for i in [0, 1, 2, 4, 5] {
        assert_eq!(d.axis(i).fault(), None, "axis {i}");
        assert_eq!(d.feedback().fault_code[i], 0);
        assert_eq!(d.axis(i).state(), DriveState::SwitchOnDisabled, "axis {i}");
        assert!(d.axis(i).brake_engaged());
    }
}

#[test]
fn i2t_overload_trips_after_the_peak_time() {
    let cfg = ServoConfig::default();
    let mut a = enabled_axis(&cfg, OperationMode::Cst, 0.67);
    let i_max = a.params().i_max_a;
    let dt = a.params().dt_s;
    let mut t = 0.0;
    // A stalled axis (10⁹ kg) at peak current.
    while a.fault().is_none() && t < 5.0 {
        a.set_target_current_a(i_max);
        a.step_isolated(1e9, 0.0);
        t += dt;
    }
    println!(
        "I²t: peak current {i_max:.2} A tripped after {t:.3} s (rated {} s)",
        cfg.faults.i2t_peak_time_s
    );
    assert_eq!(a.fault(), Some(DriveFault::Overload));
    assert_eq!(a.fault_code(), 0x2310);
    // The current ramps up in ≈ 1 ms, so a hair later than 3 s.
    assert!((t - 3.0).abs() < 0.01, "{t}");
    // Rated current never trips.
    let mut a = enabled_axis(&cfg, OperationMode::Cst, 0.67);
    for _ in 0..(10.0 / dt) as usize {
        a.set_target_current_a(a.params().i_rated_a);
        a.step_isolated(1e9, 0.0);
    }
    assert_eq!(a.fault(), None);
}

#[test]
fn following_error_faults_when_the_axis_cannot_follow() {
    let cfg = ServoConfig::default();
    let mut a = enabled_axis(&cfg, OperationMode::Csp, 0.67);
    // 4 kN pushing the leg in: more than the 2.5 kN the motor can deliver.
    let mut x_min: f64 = 1.0;
    for _ in 0..(0.5 / a.params().dt_s) as usize {
        a.set_target_position_m(0.67);
        a.step_isolated(140.0, 4000.0);
        x_min = x_min.min(a.position_m());
        if a.fault().is_some() {
            break;
        }
    }
    println!(
        "following error: tripped at {:.2} mm below the demand",
        (0.67 - x_min) * 1e3
    );
    assert_eq!(a.fault(), Some(DriveFault::FollowingError));
    assert_eq!(a.fault_code(), 0x8611);
    assert!((0.67 - x_min) > cfg.faults.following_error_limit_m);
    assert!((0.67 - x_min) < cfg.faults.following_error_limit_m + 1e-3);
}

#[test]
fn mains_loss_ends_in_undervoltage_and_reset_waits_for_the_bus() {
    let cfg = ServoConfig::default();
    let (mut d, rig) = drives_at_neutral(&cfg, 5);
    let neutral = rig.inverse(&Pose::NEUTRAL);
    d.set_mains_voltage_v(0.0);
    let mut frames = 0;
    while d.all_enabled() && frames < 1000 {
        d.step_frame(Some(&neutral), FRAME_PERIOD_S);
        frames += 1;
    }
    let bus = d.axis(0).dc_bus_v();
    println!(
        "mains lost: undervoltage after {:.2} s, bus {bus:.0} V",
        frames as f64 * FRAME_PERIOD_S
    );
    for i in 0..6 {
        assert_eq!(
            d.axis(i).fault(),
            Some(DriveFault::DcBusUndervoltage),
            "axis {i}"
        );
        assert_eq!(d.feedback().fault_code[i], 0x3220);
        assert!(d.axis(i).brake_engaged());
    }
    assert!(bus < cfg.inverter.undervoltage_v);
    // While the bus is low a reset is refused.
    d.reset_faults();
    assert!((0..6).all(|i| d.axis(i).state() == DriveState::Fault));
    // Mains back: the bus recharges, the reset goes through, and the drives
    // enable again.
    d.set_mains_voltage_v(cfg.inverter.dc_bus_nominal_v);
    d.advance(0.1);
    d.reset_faults();
    assert!((0..6).all(|i| d.axis(i).state() == DriveState::SwitchOnDisabled));
    assert!((0..6).all(|i| d.axis(i).fault().is_none()));
    d.power_up(&d.actual_legs_m()).expect("re-enable");
    hold(&mut d, &neutral, 25);
    assert!(d.all_enabled());
}

#[test]
fn overvoltage_on_one_axis_is_reported_on_that_axis_only() {
    let cfg = ServoConfig::default();
    let (mut d, rig) = drives_at_neutral(&cfg, 5);
    d.axis_mut(2)
        .set_dc_bus_v(cfg.inverter.overvoltage_v + 10.0);
    let fb = d.step_frame(Some(&rig.inverse(&Pose::NEUTRAL)), FRAME_PERIOD_S);
    assert_eq!(fb.fault_code, [0, 0, 0x3210, 0, 0, 0]);
    assert_eq!(d.axis(2).state(), DriveState::Fault);
}

#[test]
fn without_group_stop_the_other_axes_keep_going() {
    let mut cfg = ServoConfig::default();
    cfg.faults.group_stop_on_fault = false;
    let (mut d, rig) = drives_at_neutral(&cfg, 5);
    d.axis_mut(2)
        .set_dc_bus_v(cfg.inverter.overvoltage_v + 10.0);
    hold(&mut d, &rig.inverse(&Pose::NEUTRAL), 10);
    for i in [0, 1, 3, 4, 5] {
        assert_eq!(d.axis(i).state(), DriveState::OperationEnabled);
    }
}
