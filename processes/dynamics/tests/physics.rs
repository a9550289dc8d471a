//! Behaviour of the bicycle model against closed-form physics: coast-down,
//! steady turn, RK4 order, standstill, signs, validation.

use hexacue_common::config::dynamics::{DynamicsConfig, OutputFrame};
use hexacue_common::constants::{FRAME_PERIOD_S, GRAVITY_MPS2};
use hexacue_common::wire::{DriverInput, VehicleMotion};
use hexacue_dynamics::{Bicycle, BicycleState, DynamicsError};

const G: f64 = GRAVITY_MPS2;

fn bike(cfg: &DynamicsConfig) -> Bicycle {
    Bicycle::new(cfg).expect("valid config")
}

fn moving(b: &mut Bicycle, speed: f64) {
    b.set_state(BicycleState {
        speed_mps: speed,
        ..BicycleState::default()
    });
}

fn input(steer: f64, torque: f64, brake: f64) -> DriverInput {
    DriverInput {
        steer_rad: steer,
        pedal_torque_nm: torque,
        brake,
    }
}

/// Rear-wheel torque that balances rolling resistance and drag at `u` on level ground.
fn cruise_torque(cfg: &DynamicsConfig, u: f64) -> f64 {
    let r = &cfg.resistance;
    let force =
        r.rolling_coeff * cfg.mass_kg * G + 0.5 * r.air_density_kg_m3 * r.drag_area_m2 * u * u;
    force * cfg.wheel_radius_m
}

#[test]
fn coast_down_matches_the_closed_form_and_stops_at_zero() {
    let cfg = DynamicsConfig::default();
    let mut b = bike(&cfg);
    let u0 = 10.0;
    moving(&mut b, u0);
    // m·u̇ = −Crr·m·g − ½ρ·CdA·u²  →  u(t) = √(a/b)·tan(atan(u0·√(b/a)) − √(ab)·t).
    let a = cfg.resistance.rolling_coeff * G;
    let k = 0.5 * cfg.resistance.air_density_kg_m3 * cfg.resistance.drag_area_m2 / cfg.mass_kg;
    let phase0 = (u0 * (k / a).sqrt()).atan();
    let t_stop = phase0 / (a * k).sqrt();
    let analytic = |t: f64| ((a / k).sqrt() * (phase0 - (a * k).sqrt() * t).tan()).max(0.0);

    let frames = ((t_stop + 10.0) / FRAME_PERIOD_S) as usize;
    let mut worst: f64 = 0.0;
    let mut stopped_at = None;
    let mut last = u0;
    for i in 1..=frames {
        let t = i as f64 * FRAME_PERIOD_S;
        let m = b.step(&input(0.0, 0.0, 0.0), FRAME_PERIOD_S);
        let u = b.state().speed_mps;
        assert!(u >= 0.0, "never negative: {u} at {t}");
        assert!(u <= last, "coasting never speeds up");
        last = u;
        assert_eq!(m.speed_mps, u);
        if t < t_stop - 0.1 {
            worst = worst.max((u - analytic(t)).abs());
        }
        if u == 0.0 && stopped_at.is_none() {
            stopped_at = Some(t);
        }
        if let Some(ts) = stopped_at {
            assert_eq!(u, 0.0, "stays stopped ({ts} s)");
        }
    }
    eprintln!(
        "coast-down: max |u − analytic| = {worst:e} m/s, stop {stopped_at:?} s vs {t_stop} s"
    );
    assert!(worst < 1e-7, "max |u − analytic| = {worst:e} m/s");
    let ts = stopped_at.expect("the bicycle stops");
    assert!(
        (ts - t_stop).abs() < 0.05,
        "stopped at {ts} s, analytic {t_stop} s"
    );
    // At rest on level ground: f = (0, 0, +g), nothing rotates.
    let m = b.motion();
    assert_eq!(m.specific_force_mps2, [0.0, 0.0, G]);
    assert_eq!(m.angular_velocity_rad_s, [0.0; 3]);
    assert_eq!(b.state().position_m[1], 0.0, "straight line");
}

#[test]
fn braking_decelerates_at_the_configured_rate_and_never_reverses() {
    let cfg = DynamicsConfig::default();
    let mut b = bike(&cfg);
    moving(&mut b, 5.0);
    let m = b.step(&input(0.0, 0.0, 1.0), FRAME_PERIOD_S);
    let u = b.state().speed_mps;
    let k = 0.5 * cfg.resistance.air_density_kg_m3 * cfg.resistance.drag_area_m2 / cfg.mass_kg;
    let decel = cfg.limits.brake_decel_max_mps2 + cfg.resistance.rolling_coeff * G + k * u * u;
    assert!(
        (m.specific_force_mps2[0] + decel).abs() < 1e-9,
        "f_x = {} vs −{decel}",
        m.specific_force_mps2[0]
    );
    for _ in 0..200 {
        let m = b.step(&input(0.0, 0.0, 1.0), FRAME_PERIOD_S);
        assert!(b.state().speed_mps >= 0.0);
        assert!(
            m.specific_force_mps2[0] <= 0.0,
            "brake never pushes forward"
        );
    }
    assert_eq!(b.state().speed_mps, 0.0);
    assert_eq!(b.motion().specific_force_mps2, [0.0, 0.0, G]);
    // Half brake gives half the brake deceleration.
    moving(&mut b, 5.0);
    let m = b.step(&input(0.0, 0.0, 0.5), FRAME_PERIOD_S);
    let u = b.state().speed_mps;
    let half = 0.5 * cfg.limits.brake_decel_max_mps2 + cfg.resistance.rolling_coeff * G + k * u * u;
    assert!((m.specific_force_mps2[0] + half).abs() < 1e-9);
}

/// Radius of the circle through three points.
fn circumradius(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let d = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    d(a, b) * d(b, c) * d(c, a) / (2.0 * cross.abs())
}

/// Ride a steady turn at `speed`: the straight-line cruise torque plus a
/// stiff speed hold for the turn's own loss (tyre slip: cornering drag).
fn steady_turn(steer: f64, speed: f64) -> (BicycleState, f64, VehicleMotion) {
    let cfg = DynamicsConfig::default();
    let mut b = bike(&cfg);
    moving(&mut b, speed);
    let mut path = Vec::new();
    let mut m = b.motion();
    for i in 0..1000 {
        let hold = 200.0 * (speed - b.state().speed_mps);
        let drive = input(steer, cruise_torque(&cfg, speed) + hold, 0.0);
        m = b.step(&drive, FRAME_PERIOD_S);
        if i >= 700 && i % 50 == 0 {
            path.push(b.state().position_m);
        }
    }
    let n = path.len();
    let radius = circumradius(path[0], path[n / 2], path[n - 1]);
    (*b.state(), radius, m)
}

#[test]
fn steady_turn_leans_atan_u2_over_rg() {
    for (steer, speed) in [(0.05, 6.0), (0.03, 9.0), (0.15, 3.0), (-0.08, 5.0)] {
        let (s, radius, m) = steady_turn(steer, speed);
        let u = s.speed_mps;
        assert!(
            (u - speed).abs() < 0.01,
            "cruise torque holds the speed: {u}"
        );
        let expect = (u * u / (radius * G)).atan();
        // Left turn (steer > 0) → lean left → negative ISO roll.
        let lean = -s.lean_rad * steer.signum();
        eprintln!(
            "steady turn δ {steer}, u {u:.3}: lean {lean:.6} vs {expect:.6} ({:+.4} %), R {radius:.3} m",
            100.0 * (lean - expect) / expect
        );
        assert!(
            (lean - expect).abs() < 0.02 * expect,
            "steer {steer}, u {u}: lean {lean} vs atan(u²/Rg) = {expect} (R = {radius} m)"
        );
        // The path radius agrees with u/r too.
        let r_from_rate = u / s.yaw_rate_rad_s.abs();
        assert!((radius - r_from_rate).abs() < 0.01 * radius);
        assert_eq!(m.attitude_rad[0], s.lean_rad);
    }
}

fn final_state(max_substep_s: f64) -> [f64; 8] {
    let mut cfg = DynamicsConfig::default();
    cfg.integrator.max_substep_s = max_substep_s;
    let mut b = bike(&cfg);
    moving(&mut b, 8.0);
    for i in 0..50 {
        let t = i as f64 * FRAME_PERIOD_S;
        let steer = 0.05 * (std::f64::consts::TAU * 0.5 * t).sin() + 0.02;
        b.step(&input(steer, 25.0, 0.0), FRAME_PERIOD_S);
    }
    let s = b.state();
    [
        s.position_m[0],
        s.position_m[1],
        s.heading_rad,
        s.speed_mps,
        s.lateral_velocity_mps,
        s.yaw_rate_rad_s,
        s.lean_rad,
        s.lean_rate_rad_s,
    ]
}

#[test]
fn rk4_error_falls_at_fourth_order() {
    let reference = final_state(0.005 / 64.0);
    let err = |h: f64| {
        let s = final_state(h);
        s.iter()
            .zip(reference.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let e: Vec<f64> = [0.005, 0.0025, 0.00125].iter().map(|&h| err(h)).collect();
    eprintln!(
        "RK4 errors at h = 5, 2.5, 1.25 ms: {e:?}; ratios {:?}",
        [e[0] / e[1], e[1] / e[2]]
    );
    for w in e.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (10.0..=22.0).contains(&ratio),
            "halving h should cut the error ≈ 16×: errors {e:?}, ratio {ratio}"
        );
    }
    assert!(e[0] > 1e-13, "errors above round-off: {e:?}");
}

#[test]
fn standstill_with_steering_is_finite_and_still() {
    let cfg = DynamicsConfig::default();
    let mut b = bike(&cfg);
    for steer in [
        0.0,
        0.7,
        -0.7,
        10.0,
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
    ] {
        for brake in [0.0, 1.0] {
            let m = b.step(&input(steer, 0.0, brake), FRAME_PERIOD_S);
            let s = b.state();
            assert_eq!(s.speed_mps, 0.0);
            assert_eq!(s.yaw_rate_rad_s, 0.0);
            assert_eq!(s.lateral_velocity_mps, 0.0);
            assert_eq!(s.lean_rad, 0.0);
            assert_eq!(m.specific_force_mps2, [0.0, 0.0, G]);
        }
    }
    // Starting from rest at full lock: through the kinematic band without NaN.
    let mut prev_r = 0.0;
    for _ in 0..500 {
        let m = b.step(&input(0.7, 60.0, 0.0), FRAME_PERIOD_S);
        assert!(m
            .specific_force_mps2
            .iter()
            .chain(m.angular_velocity_rad_s.iter())
            .chain(m.position_m.iter())
            .all(|v| v.is_finite()));
        let r = b.state().yaw_rate_rad_s;
        assert!(
            (r - prev_r).abs() < 0.1,
            "yaw rate continuous: {prev_r} → {r}"
        );
        prev_r = r;
    }
}

#[test]
fn low_speed_follows_the_kinematic_model_and_stays_smooth() {
    let cfg = DynamicsConfig::default();
    // A large steer, so that tan δ (the kinematic turn) and δ differ by 9 %.
    let steer: f64 = 0.5;
    let hold_speed = |u: f64| {
        let mut b = bike(&cfg);
        moving(&mut b, u);
        for _ in 0..200 {
            let hold = 200.0 * (u - b.state().speed_mps);
            b.step(
                &input(steer, cruise_torque(&cfg, u) + hold, 0.0),
                FRAME_PERIOD_S,
            );
        }
        *b.state()
    };
    // At walking pace the slips (referred to 2 m/s) are tiny: the turn is
    // the kinematic one, r = u·tan δ / L, the rear wheel does not slip.
    let s = hold_speed(0.5);
    let r_kin = s.speed_mps * steer.tan() / cfg.wheelbase_m;
    assert!(
        (s.yaw_rate_rad_s - r_kin).abs() < 5e-3 * r_kin,
        "{} vs {r_kin}",
        s.yaw_rate_rad_s
    );
    // With speed the tyres need slip for the growing lateral force: the
    // steady yaw rate per unit speed falls, smoothly (no model switch).
    let mut last = f64::NAN;
    for i in 0..=40 {
        let u = 0.1 + 0.06 * f64::from(i);
        let s = hold_speed(u);
        let ratio = s.yaw_rate_rad_s / s.speed_mps * cfg.wheelbase_m;
        assert!(
            ratio > 0.8 * steer && ratio <= steer.tan() + 1e-9,
            "u {u}: {ratio}"
        );
        if last.is_finite() {
            assert!(
                ratio <= last + 1e-9 && last - ratio < 0.01,
                "smooth at u {u}: {last} → {ratio}"
            );
        }
        last = ratio;
    }
}

#[test]
fn signs_of_a_left_turn() {
    let (s, _, m) = steady_turn(0.08, 6.0);
    assert!(s.yaw_rate_rad_s > 0.0, "steer left → positive yaw rate");
    assert!(
        s.heading_rad > 0.0 && s.position_m[1] > 0.0,
        "turns to the left (+y)"
    );
    assert!(
        s.lean_rad < 0.0,
        "left lean is negative ISO roll (right side up)"
    );
    assert!(m.attitude_rad[0] < 0.0);
    assert!(m.angular_velocity_rad_s[2] > 0.0);
    // Road frame: lateral specific force toward the centre ≈ u·r.
    let ur = s.speed_mps * s.yaw_rate_rad_s;
    let fy = m.specific_force_mps2[1];
    assert!(
        fy > 0.0 && (fy - ur).abs() < 0.05 * ur,
        "f_y {fy} vs u·r {ur}"
    );
    assert!(
        (m.specific_force_mps2[2] - G).abs() < 0.05,
        "road frame f_z ≈ g"
    );
    // Steady: in the road frame the rotation is pure yaw.
    assert!(m.angular_velocity_rad_s[0].abs() < 1e-6 && m.angular_velocity_rad_s[1].abs() < 1e-6);
}

#[test]
fn body_frame_turn_is_coordinated() {
    let cfg = DynamicsConfig {
        output_frame: OutputFrame::Body,
        ..DynamicsConfig::default()
    };
    let mut b = bike(&cfg);
    moving(&mut b, 6.0);
    let mut m = b.motion();
    for _ in 0..1000 {
        m = b.step(&input(0.08, cruise_torque(&cfg, 6.0), 0.0), FRAME_PERIOD_S);
    }
    let s = b.state();
    let ur = s.speed_mps * s.yaw_rate_rad_s;
    let f = m.specific_force_mps2;
    // Leaning with the bike, the rider feels almost no side force and more weight.
    assert!(f[1].abs() < 0.05 * ur, "body f_y {} vs u·r {ur}", f[1]);
    let total = (G * G + ur * ur).sqrt();
    assert!(
        (f[2] - total).abs() < 0.02 * total,
        "body f_z {} vs √(g²+(ur)²) {total}",
        f[2]
    );
    // A gyro on the leaned frame sees the yaw rate split into q and r.
    let w = m.angular_velocity_rad_s;
    let r = s.yaw_rate_rad_s;
    assert!((w[1] - r * s.lean_rad.sin()).abs() < 1e-6);
    assert!((w[2] - r * s.lean_rad.cos()).abs() < 1e-6);
}

#[test]
fn level_ground_keeps_z_and_pitch_exactly_zero() {
    // A Fig. 6/7-style ride: pedal off, weave, brake, turn.
    let cfg = DynamicsConfig::default();
    let mut b = bike(&cfg);
    for i in 0..3000 {
        let t = i as f64 * FRAME_PERIOD_S;
        let steer = 0.15 * (0.4 * t).sin();
        let (torque, brake) = if t < 20.0 {
            (30.0, 0.0)
        } else if t < 40.0 {
            (0.0, 0.0)
        } else {
            (0.0, 0.3)
        };
        let m = b.step(&input(steer, torque, brake), FRAME_PERIOD_S);
        let s = b.state();
        assert_eq!(s.pitch_rad, 0.0);
        assert_eq!(s.pitch_rate_rad_s, 0.0);
        assert_eq!(s.bounce_m, 0.0);
        assert_eq!(m.position_m[2], 0.0);
        assert_eq!(m.attitude_rad[1], 0.0);
    }
    assert!(b.state().distance_m > 50.0, "it did ride");
}

#[test]
fn validation_errors_name_the_key() {
    let cfg = DynamicsConfig {
        wheel_radius_m: 0.0,
        ..DynamicsConfig::default()
    };
    let err = Bicycle::new(&cfg).expect_err("radius 0 is invalid");
    assert!(matches!(err, DynamicsError::Config(_)));
    let msg = err.to_string();
    assert!(
        msg.contains("dynamics.wheel_radius_m") && msg.contains("0.1"),
        "{msg}"
    );

    let mut cfg = DynamicsConfig::default();
    cfg.resistance.drag_area_m2 = f64::NAN;
    let msg = Bicycle::new(&cfg)
        .expect_err("NaN drag area is invalid")
        .to_string();
    assert!(msg.contains("dynamics.resistance.drag_area_m2"), "{msg}");
}
