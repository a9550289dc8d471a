//! Tracking: a harsh synthetic ride and the accuracy of the 500 Hz
//! load-mapping update. (The built-in figure6 ride through the whole chain
//! is tracked in the stack's tests, tests/chain.rs.)
//!
//! Following error is measured as the drive reports it: the interpolated
//! (and smoothed) position demand minus the actual leg length, CiA 402
//! object 0x60F4.

use crate::common;

use std::f64::consts::TAU;

use hexacue_common::config::servo::ServoConfig;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use hexacue_servo::ServoDrives;

/// A harsher ride than the washout produces (not from the chain): surge
/// ±50 mm sweeping 0.3 → 1 → 0.3 Hz, sway ±30 mm at 0.4 Hz, heave ±10 mm at
/// 0.7 Hz, roll ±4°, pitch ±3°, yaw ±2°, faded in and out over 5 s.
fn stress_poses(seconds: f64) -> Vec<Pose> {
    let frames = (seconds / FRAME_PERIOD_S).round() as usize;
    let mut phase = 0.0_f64;
    (0..frames)
        .map(|k| {
            let t = k as f64 * FRAME_PERIOD_S;
            let w = (t / 5.0).min(1.0) * ((seconds - t) / 5.0).clamp(0.0, 1.0);
            let f = 0.3 + 0.7 * (0.5 - 0.5 * (TAU * t / 30.0).cos());
            phase += TAU * f * FRAME_PERIOD_S;
            Pose {
                x_m: w * 0.05 * phase.sin(),
                y_m: w * 0.03 * (TAU * 0.4 * t).sin(),
                z_m: w * 0.01 * (TAU * 0.7 * t).sin(),
                roll_rad: w * 4f64.to_radians() * (TAU * 0.2 * t).sin(),
                pitch_rad: w * 3f64.to_radians() * (TAU * 0.25 * t + 1.0).sin(),
                yaw_rad: w * 2f64.to_radians() * (TAU * 0.5 * t).sin(),
            }
        })
        .collect()
}

/// What a ride did to the drives.
#[derive(Debug, Default)]
struct Run {
    max_following_error_m: [f64; 6],
    /// Largest |actual − commanded| over the translation axes, m, and the
    /// rotation axes, rad, against the command delayed by the demand
    /// filter's W/2 (the setpoint of a frame is reached at its end).
    max_pose_error: (f64, f64),
    /// The same against the undelayed command.
    max_pose_error_undelayed: (f64, f64),
    max_iq_a: f64,
    max_leg_speed_mps: f64,
    legs: Vec<[f64; 6]>,
    iq: Vec<[f64; 6]>,
}

fn ride(cfg: &ServoConfig, rig: &StewartPlatform, poses: &[Pose]) -> Run {
    let mut d = ServoDrives::new(cfg, rig.clone(), FRAME_PERIOD_S).expect("drives");
    d.power_up(&rig.inverse(&poses[0])).expect("power up");
    let mut run = Run::default();
    let err = |a: &Pose, c: &Pose| {
        let (a, c) = (a.to_array(), c.to_array());
        let t = (0..3).map(|i| (a[i] - c[i]).abs()).fold(0.0, f64::max);
        let r = (3..6).map(|i| (a[i] - c[i]).abs()).fold(0.0, f64::max);
        (t, r)
    };
    let max2 = |m: &mut (f64, f64), e: (f64, f64)| {
        m.0 = m.0.max(e.0);
        m.1 = m.1.max(e.1);
    };
    for (k, pose) in poses.iter().enumerate() {
        let fb = d.step_frame(Some(&rig.inverse(pose)), FRAME_PERIOD_S);
        assert_eq!(
            fb.fault_code, [0; 6],
            "frame {k}: faults {:x?}",
            fb.fault_code
        );
        assert!(d.all_enabled(), "frame {k}");
        for i in 0..6 {
            run.max_following_error_m[i] =
                run.max_following_error_m[i].max(fb.following_error_m[i].abs());
            run.max_iq_a = run.max_iq_a.max(fb.iq_a[i].abs());
            run.max_leg_speed_mps = run.max_leg_speed_mps.max(fb.actual_velocity_mps[i].abs());
        }
        let prev = if k > 0 { poses[k - 1] } else { *pose };
        let delayed = Pose::from_array(std::array::from_fn(|i| {
            0.5 * (pose.to_array()[i] + prev.to_array()[i])
        }));
        let actual = d.actual_pose();
        max2(&mut run.max_pose_error, err(&actual, &delayed));
        max2(&mut run.max_pose_error_undelayed, err(&actual, pose));
        run.legs.push(fb.actual_leg_m);
        run.iq.push(fb.iq_a);
    }
    assert_eq!(d.fk_failures(), 0);
    run
}

fn report(name: &str, r: &Run) {
    println!(
        "{name}: max following error per axis [µm] {:?}",
        r.max_following_error_m.map(|v| (v * 1e7).round() / 10.0)
    );
    println!(
        "{name}: max pose error vs command delayed 10 ms: {:.3} mm, {:.4}°; undelayed: {:.2} mm, {:.3}°",
        r.max_pose_error.0 * 1e3,
        r.max_pose_error.1.to_degrees(),
        r.max_pose_error_undelayed.0 * 1e3,
        r.max_pose_error_undelayed.1.to_degrees()
    );
    println!(
        "{name}: peak |iq| {:.2} A, peak leg speed {:.3} m/s",
        r.max_iq_a, r.max_leg_speed_mps
    );
}

#[test]
fn harsher_synthetic_ride_is_tracked_within_1mm() {
    let cfg = ServoConfig::default();
    let rig = common::rig();
    let r = ride(&cfg, &rig, &stress_poses(60.0));
    report("stress", &r);
    for (i, fe) in r.max_following_error_m.iter().enumerate() {
        assert!(*fe < 1e-3, "axis {i}: following error {fe} m");
    }
    assert!(
        r.max_pose_error.0 < 1e-3,
        "translation {}",
        r.max_pose_error.0
    );
    assert!(
        r.max_pose_error.1 < 0.1f64.to_radians(),
        "rotation {}",
        r.max_pose_error.1
    );
    assert!(r.max_leg_speed_mps > 0.15, "the stress ride must be brisk");
}

#[test]
fn default_load_update_rate_matches_updating_every_substep() {
    // The load mapping (FK pose, Jacobian, leg-space mass matrix, gravity)
    // at the default rate (500 Hz) against the reference of recomputing it
    // every 62.5 µs substep.
    let rig = common::rig();
    let poses = stress_poses(12.0);
    let fast = ServoConfig::default();
    let mut exact = ServoConfig::default();
    exact.control.load_update_hz = exact.control.current_loop_hz;
    let a = ride(&fast, &rig, &poses);
    let b = ride(&exact, &rig, &poses);
    let mut dx: f64 = 0.0;
    let mut di: f64 = 0.0;
    for (k, (la, lb)) in a.legs.iter().zip(&b.legs).enumerate() {
        for i in 0..6 {
            dx = dx.max((la[i] - lb[i]).abs());
            di = di.max((a.iq[k][i] - b.iq[k][i]).abs());
        }
    }
    println!(
        "{} Hz vs 16 kHz load update: max leg difference {:.3} µm, max iq difference {:.4} A (peak iq {:.2} A)",
        fast.control.load_update_hz,
        dx * 1e6,
        di,
        b.max_iq_a
    );
    assert!(dx < 5e-6, "leg difference {dx}");
    assert!(di < 0.02 * b.max_iq_a, "iq difference {di}");
}

/// The actual pose is computed when asked for (the servo process never
/// asks): asking every frame or once in 250 frames gives the same physics
/// bit for bit and the same pose to within a nanometre / nanoradian (only
/// the forward kinematics' warm start differs).
#[test]
fn the_actual_pose_is_the_same_whenever_it_is_asked_for() {
    let cfg = ServoConfig::default();
    let (mut every, rig) = common::drives_at_neutral(&cfg, 5);
    let mut rarely = every.clone();
    let poses = stress_poses(20.0);
    for (k, pose) in poses.iter().enumerate() {
        let legs = rig.inverse(pose);
        let a = every.step_frame(Some(&legs), FRAME_PERIOD_S);
        let b = rarely.step_frame(Some(&legs), FRAME_PERIOD_S);
        let p_every = every.actual_pose();
        assert_eq!(a, b, "frame {k}");
        if k % 250 == 249 {
            let (p, q) = (rarely.actual_pose().to_array(), p_every.to_array());
            let e = (0..6).map(|i| (p[i] - q[i]).abs()).fold(0.0, f64::max);
            assert!(e < 1e-9, "frame {k}: {e:e}");
        }
    }
    assert_eq!(every.fk_failures(), 0);
    assert_eq!(rarely.fk_failures(), 0);
}
