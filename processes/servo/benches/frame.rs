//! Cost of one 20 ms frame of the six-axis emulator (320 current-loop
//! substeps, coupled load updated at 500 Hz), and of its parts.
//!
//! `cargo bench -p hexacue-servo -- --warm-up-time 1 --measurement-time 3`

// criterion_group! generates an undocumented pub fn.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hexacue_common::config::{kinematics::KinematicsConfig, servo::ServoConfig};
use hexacue_common::{constants::FRAME_PERIOD_S, Pose};
use hexacue_kinematics::StewartPlatform;
use hexacue_servo::{controlword, LegLimits, ServoAxis, ServoDrives};

fn rig() -> StewartPlatform {
    StewartPlatform::new(&KinematicsConfig::default()).expect("default geometry")
}

/// A moving pose (surge, roll, heave) at frame `k`.
fn pose(k: u64) -> Pose {
    let t = k as f64 * FRAME_PERIOD_S;
    Pose {
        x_m: 0.04 * (std::f64::consts::TAU * 0.5 * t).sin(),
        z_m: 0.01 * (std::f64::consts::TAU * 0.7 * t).sin(),
        roll_rad: 0.05 * (std::f64::consts::TAU * 0.3 * t).sin(),
        ..Pose::NEUTRAL
    }
}

fn bench_frame(c: &mut Criterion) {
    let rig = rig();
    let cfg = ServoConfig::default();
    let mut drives = ServoDrives::new(&cfg, rig.clone(), FRAME_PERIOD_S).expect("drives");
    drives
        .power_up(&rig.inverse(&Pose::NEUTRAL))
        .expect("power up");
    // Precomputed setpoints: the bench measures the emulator, not IK.
    let setpoints: Vec<[f64; 6]> = (0..1500).map(|k| rig.inverse(&pose(k))).collect();
    let mut k = 0usize;
    c.bench_function("six_axis_frame_20ms", |b| {
        b.iter(|| {
            let fb = drives.step_frame(Some(&setpoints[k % setpoints.len()]), FRAME_PERIOD_S);
            k += 1;
            black_box(fb)
        })
    });
    assert!(drives.all_enabled(), "the bench ride must not fault");

    let limits = LegLimits {
        min_m: rig.leg_min_m(),
        max_m: rig.leg_max_m(),
    };
    let mut axis = ServoAxis::new(
        &cfg,
        limits,
        140.0,
        FRAME_PERIOD_S,
        rig.neutral_leg_length_m(),
    );
    axis.set_controlword(controlword::SHUTDOWN);
    axis.set_controlword(controlword::ENABLE_OPERATION);
    c.bench_function("single_axis_substep", |b| {
        b.iter(|| {
            axis.set_target_position_m(black_box(rig.neutral_leg_length_m()));
            axis.step_isolated(black_box(140.0), black_box(330.0));
        })
    });
}

criterion_group!(benches, bench_frame);
criterion_main!(benches);
