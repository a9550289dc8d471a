//! One washout frame: fuzzy mode (margins of the last pose in closed form,
//! fuzzy tuning, every filter re-discretized) and, for comparison, fixed
//! mode and the margin computation alone via bisection
//! (`StewartPlatform::distance_to_boundary`, what the closed form replaces).

#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hexacue_common::config::kinematics::KinematicsConfig;
use hexacue_common::constants::{FRAME_PERIOD_S as DT, GRAVITY_MPS2 as G};
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutConfig, WashoutMode};

/// A busy input: every axis moving, platform off neutral.
fn input(k: u64) -> ([f64; 3], [f64; 3]) {
    let t = (k % 5000) as f64 * DT;
    (
        [
            2.0 * (0.5 * t).sin(),
            1.5 * (0.3 * t).cos(),
            G + 0.5 * (1.1 * t).sin(),
        ],
        [
            0.1 * (0.7 * t).sin(),
            0.05 * (0.9 * t).cos(),
            -0.2 * (0.2 * t).cos(),
        ],
    )
}

fn bench(c: &mut Criterion) {
    let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("default rig");
    for (name, mode, stage) in [
        ("washout_step_fuzzy", WashoutMode::Fuzzy, true),
        ("washout_step_fixed", WashoutMode::Fixed, true),
        ("washout_step_fuzzy_stage_off", WashoutMode::Fuzzy, false),
    ] {
        let mut cfg = WashoutConfig {
            mode,
            ..WashoutConfig::default()
        };
        cfg.workspace.enabled = stage;
        let mut w = Washout::new(&cfg, rig.clone(), DT).expect("valid config");
        // Warm into a moving state.
        for k in 0..500 {
            let (f, r) = input(k);
            w.step(&f, &r);
        }
        let mut k = 500u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                let (f, r) = input(k);
                k += 1;
                black_box(w.step(black_box(&f), black_box(&r)))
            })
        });
    }
    let pose = Pose {
        x_m: 0.05,
        y_m: -0.03,
        z_m: 0.02,
        roll_rad: 0.05,
        pitch_rad: -0.08,
        yaw_rad: 0.1,
    };
    c.bench_function("margins_by_bisection_6_axes", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for k in 0..6 {
                let mut d = [0.0; 6];
                d[k] = if pose.to_array()[k] < 0.0 { -1.0 } else { 1.0 };
                s += rig.distance_to_boundary(black_box(&pose), &d);
            }
            black_box(s)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
