//! Terrain (grade, bumps) and the head-motion output: signs, magnitudes and
//! consistency of the analytic accelerations with finite differences of the
//! simulated pose.

use hexacue_common::config::dynamics::{Bump, DynamicsConfig, GradePoint, OutputFrame};
use hexacue_common::constants::{FRAME_PERIOD_S, GRAVITY_MPS2};
use hexacue_common::frames::rotation_rpy;
use hexacue_common::wire::{DriverInput, VehicleMotion};
use hexacue_dynamics::{Bicycle, BicycleState};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

const G: f64 = GRAVITY_MPS2;

fn coast() -> DriverInput {
    DriverInput::default()
}

fn bike_at(cfg: &DynamicsConfig, speed: f64) -> Bicycle {
    let mut b = Bicycle::new(cfg).expect("valid config");
    b.set_state(BicycleState {
        speed_mps: speed,
        ..BicycleState::default()
    });
    b
}

fn constant_grade(percent: f64) -> DynamicsConfig {
    let mut cfg = DynamicsConfig::default();
    cfg.terrain.grade_points = vec![GradePoint {
        distance_m: 0.0,
        grade_percent: percent,
    }];
    cfg
}

#[test]
fn uphill_decelerates_more_and_pitches_nose_up() {
    // Without drag the coast-down deceleration is constant: g·sin γ + Crr·g·cos γ.
    let no_drag = |percent: f64| {
        let mut cfg = constant_grade(percent);
        cfg.resistance.drag_area_m2 = 0.0;
        cfg
    };
    let run = |cfg: &DynamicsConfig| {
        let mut b = bike_at(cfg, 8.0);
        let mut m = b.motion();
        for _ in 0..250 {
            m = b.step(&coast(), FRAME_PERIOD_S);
        }
        (*b.state(), m)
    };
    let (s_level, _) = run(&no_drag(0.0));
    let (s_up, m_up) = run(&no_drag(5.0));
    let (s_down, m_down) = run(&no_drag(-5.0));
    let crr = DynamicsConfig::default().resistance.rolling_coeff;
    let gamma = (0.05f64).atan();
    let t = 250.0 * FRAME_PERIOD_S;
    assert!((s_level.speed_mps - (8.0 - crr * G * t)).abs() < 1e-9);
    let up_expect = 8.0 - (G * gamma.sin() + crr * G * gamma.cos()) * t;
    let down_expect = 8.0 + (G * gamma.sin() - crr * G * gamma.cos()) * t;
    assert!(
        (s_up.speed_mps - up_expect).abs() < 1e-9,
        "{} vs {up_expect}",
        s_up.speed_mps
    );
    assert!((s_down.speed_mps - down_expect).abs() < 1e-9);
    assert!(
        s_up.speed_mps < s_level.speed_mps - 2.0,
        "uphill decelerates more"
    );

    // ISO 8855: uphill = nose up = negative pitch.
    assert!((s_up.pitch_rad + gamma).abs() < 1e-12 && m_up.attitude_rad[1] < 0.0);
    assert!((s_down.pitch_rad - gamma).abs() < 1e-12 && m_down.attitude_rad[1] > 0.0);
    assert!(s_up.bounce_m > 0.0 && m_up.position_m[2] == s_up.bounce_m);
    assert!((s_up.bounce_m - 0.05 * s_up.distance_m).abs() < 1e-9);

    // An accelerometer on the pitched road frame reads only the resisting
    // forces: gravity along the slope is not a specific force.
    let f = m_up.specific_force_mps2;
    assert!((f[0] + crr * G * gamma.cos()).abs() < 1e-9, "f_x {}", f[0]);
    assert!((f[2] - G * gamma.cos()).abs() < 1e-9);
    assert!(f[1].abs() < 1e-12);

    // With drag: still more deceleration uphill, and f_x includes the drag.
    let with_drag = constant_grade(5.0);
    let (s, m) = run(&with_drag);
    let (s0, _) = run(&DynamicsConfig::default());
    assert!(s.speed_mps < s0.speed_mps - 2.0);
    let c = &with_drag.resistance;
    let resist = crr * G * gamma.cos()
        + 0.5 * c.air_density_kg_m3 * c.drag_area_m2 * s.speed_mps.powi(2) / with_drag.mass_kg;
    assert!((m.specific_force_mps2[0] + resist).abs() < 1e-9);
}

#[test]
fn grade_holds_a_bicycle_at_rest_only_with_the_brake() {
    let mut cfg = constant_grade(3.0);
    cfg.limits.brake_decel_max_mps2 = 5.0;
    let mut b = bike_at(&cfg, 0.0);
    for _ in 0..100 {
        b.step(
            &DriverInput {
                brake: 1.0,
                ..coast()
            },
            FRAME_PERIOD_S,
        );
        b.step(&coast(), FRAME_PERIOD_S);
    }
    assert_eq!(b.state().speed_mps, 0.0, "never rolls backwards");
    assert_eq!(b.state().distance_m, 0.0);
}

#[test]
fn a_bump_pitches_nose_up_then_down_and_loads_then_unloads() {
    let mut cfg = DynamicsConfig::default();
    cfg.terrain.bumps = vec![Bump {
        start_m: 5.0,
        length_m: 3.0,
        height_m: 0.05,
    }];
    let speed = 4.0;
    let mut b = bike_at(&cfg, speed);
    let (mut min_pitch, mut max_pitch) = (0.0f64, 0.0f64);
    let (mut max_fz, mut min_fz) = (G, G);
    let mut peak_z: f64 = 0.0;
    let mut min_pitch_at = 0.0;
    let mut max_pitch_at = 0.0;
    for _ in 0..200 {
        let m = b.step(&coast(), FRAME_PERIOD_S);
        let s = b.state();
        if s.pitch_rad < min_pitch {
            min_pitch = s.pitch_rad;
            min_pitch_at = s.distance_m;
        }
        if s.pitch_rad > max_pitch {
            max_pitch = s.pitch_rad;
            max_pitch_at = s.distance_m;
        }
        peak_z = peak_z.max(s.bounce_m);
        max_fz = max_fz.max(m.specific_force_mps2[2]);
        min_fz = min_fz.min(m.specific_force_mps2[2]);
    }
    assert!(
        min_pitch < -0.01 && max_pitch > 0.01,
        "{min_pitch} {max_pitch}"
    );
    assert!(
        min_pitch_at < max_pitch_at,
        "nose up first (front wheel climbs)"
    );
    assert!(peak_z > 0.03 && peak_z <= 0.05 + 1e-12, "{peak_z}");
    // Concave foot pushes up, convex crest lightens: h'' = ±(H/2)(2π/ℓ)²·u².
    let curv = 0.5 * 0.05 * (std::f64::consts::TAU / 3.0).powi(2) * speed * speed;
    assert!(
        max_fz > G + 0.3 * curv && min_fz < G - 0.3 * curv,
        "{min_fz} {max_fz}"
    );
    let s = b.state();
    assert_eq!(
        (s.pitch_rad, s.bounce_m),
        (0.0, 0.0),
        "flat again after the bump"
    );
}

/// Head position in the world from a motion sample: the bicycle leans about
/// its contact line, `h·sin φ` to the side of the reference point below the
/// centre of mass.
fn head_world(m: &VehicleMotion, head: [f64; 3], cg_height_m: f64) -> Vector3<f64> {
    let [phi, theta, psi] = m.attitude_rad;
    let contact = Vector3::new(0.0, cg_height_m * phi.sin(), 0.0);
    Vector3::from(m.position_m)
        + rotation_rpy(0.0, theta, psi) * contact
        + rotation_rpy(phi, theta, psi) * Vector3::from(head)
}

/// Largest differences between the output and finite differences of the
/// pose, sampled every `dt`: (|Δa| m/s², |Δω| rad/s, max |pitch| rad).
fn finite_difference_check(
    cfg: &DynamicsConfig,
    speed: f64,
    drive: &DriverInput,
    dt: f64,
    steps: usize,
) -> (f64, f64, f64, BicycleState) {
    // The handlebar already at the steer: a rate-limited steer changes
    // between samples, and a finite difference cannot resolve that.
    let mut b = Bicycle::new(cfg).expect("valid config");
    b.set_state(BicycleState {
        speed_mps: speed,
        steer_rad: drive.steer_rad,
        ..BicycleState::default()
    });
    let mut hist: Vec<VehicleMotion> = Vec::new();
    let (mut worst_a, mut worst_w, mut max_pitch) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        hist.push(b.step(drive, dt));
        max_pitch = max_pitch.max(b.state().pitch_rad.abs());
        let n = hist.len();
        if n < 3 {
            continue;
        }
        let (m0, m1, m2) = (&hist[n - 3], &hist[n - 2], &hist[n - 1]);
        // Acceleration: central second difference of the head position.
        let head = |m: &VehicleMotion| head_world(m, cfg.head_offset_m, cfg.lean.cg_height_m);
        let a_fd = (head(m2) - 2.0 * head(m1) + head(m0)) / (dt * dt);
        let [phi, theta, psi] = m1.attitude_rad;
        let out_rot = match cfg.output_frame {
            OutputFrame::Road => rotation_rpy(0.0, theta, psi),
            OutputFrame::Body => rotation_rpy(phi, theta, psi),
        };
        let a_out = out_rot * Vector3::from(m1.specific_force_mps2) - Vector3::new(0.0, 0.0, G);
        worst_a = worst_a.max((a_fd - a_out).norm());
        // Angular velocity: Ṙ ≈ (R₂ − R₀)/2dt and [ω]× = Rᵀ·Ṙ in the body frame.
        let r = |m: &VehicleMotion| {
            let [a, b, c] = m.attitude_rad;
            *rotation_rpy(a, b, c).matrix()
        };
        let rdot: Matrix3<f64> = (r(m2) - r(m0)) / (2.0 * dt);
        let skew = r(m1).transpose() * rdot;
        let w_body = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
        let w_out = match cfg.output_frame {
            OutputFrame::Road => rotation_rpy(phi, 0.0, 0.0) * w_body,
            OutputFrame::Body => w_body,
        };
        worst_w = worst_w.max((w_out - Vector3::from(m1.angular_velocity_rad_s)).norm());
    }
    (worst_a, worst_w, max_pitch, *b.state())
}

#[test]
fn output_matches_finite_differences_of_the_pose() {
    // Turn, lean and a hilly road together, sampled every 0.5 ms: the
    // residual is the O(dt²) error of the differences (it falls 4× per
    // halving of dt). The road is the (C∞) undulation: grade points and bumps
    // have jumps in h'' that a finite difference cannot resolve (their
    // derivatives are unit-tested).
    let mut cfg = DynamicsConfig::default();
    cfg.terrain.undulation_amplitude_m = 0.3;
    cfg.terrain.undulation_wavelength_m = 25.0;
    let drive = DriverInput {
        steer_rad: 0.1,
        pedal_torque_nm: 15.0,
        brake: 0.0,
    };
    for frame in [OutputFrame::Road, OutputFrame::Body] {
        cfg.output_frame = frame;
        let (da, dw, pitch, s) = finite_difference_check(&cfg, 5.0, &drive, 0.0005, 6000);
        assert!(pitch > 0.03, "rode over the hills: {pitch}");
        assert!(s.lean_rad < -0.05, "leaned into the turn");
        assert!(da < 1e-3, "{frame:?}: |a_fd − a_out| up to {da} m/s²");
        assert!(dw < 1e-4, "{frame:?}: |ω_fd − ω_out| up to {dw} rad/s");
    }
}

#[test]
fn output_matches_finite_differences_from_walking_pace() {
    // Accelerating from 0.5 m/s past 2 m/s (where the slips stop being
    // referred to 2 m/s) with the bars turned: consistent throughout.
    let cfg = DynamicsConfig::default();
    let drive = DriverInput {
        steer_rad: 0.3,
        pedal_torque_nm: 20.0,
        brake: 0.0,
    };
    // Sampled every 0.25 ms: the residual is the differences' O(dt²) error
    // (2.8e-4 m/s²; 1.06e-3 at 0.5 ms).
    let (da, dw, _, s) = finite_difference_check(&cfg, 0.5, &drive, 0.00025, 12000);
    assert!(s.speed_mps > 2.2, "went through the band: {}", s.speed_mps);
    assert!(da < 1e-3, "|a_fd − a_out| up to {da} m/s²");
    assert!(dw < 1e-4, "|ω_fd − ω_out| up to {dw} rad/s");
}

fn arb_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        2 => -500.0f64..500.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Whatever the input, the state and output stay finite, the speed ≥ 0
    /// and the lean within its limit.
    #[test]
    fn arbitrary_inputs_never_break_the_state(
        inputs in prop::collection::vec((arb_value(), arb_value(), arb_value()), 1..20),
        hold in 5usize..40,
        speed in 0.0f64..15.0,
    ) {
        let mut cfg = DynamicsConfig::default();
        cfg.terrain.bumps = vec![Bump { start_m: 3.0, length_m: 1.0, height_m: 0.03 }];
        let mut b = bike_at(&cfg, speed);
        let lean_max = cfg.lean.max_deg.to_radians();
        for (steer, torque, brake) in inputs {
            let i = DriverInput { steer_rad: steer, pedal_torque_nm: torque * 0.5, brake };
            for _ in 0..hold {
                let m = b.step(&i, FRAME_PERIOD_S);
                let s = b.state();
                prop_assert!(s.speed_mps >= 0.0);
                prop_assert!(s.lean_rad.abs() <= lean_max * 1.2);
                prop_assert!(m.specific_force_mps2.iter()
                    .chain(m.angular_velocity_rad_s.iter())
                    .chain(m.position_m.iter())
                    .chain(m.attitude_rad.iter())
                    .all(|v| v.is_finite()));
            }
        }
        prop_assert_eq!(b.faults().rejected_steps, 0);
    }
}
