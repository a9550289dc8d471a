//! One 20 ms dynamics frame: in a turn on level ground and on a hilly road
//! with bumps (starting at 6 m/s, pedalling up to ≈ 14 m/s), averaged over
//! the whole figure6 ride (the `builtin:figure6` keyframes: pull away,
//! cruise ≈ 6 m/s with a left and a right curve, brake to a stop, stand),
//! and pulling away from rest at full lock through the 1–2 m/s blend (the
//! stiffest frames).

// criterion_group! generates an undocumented pub fn.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hexacue_common::config::dynamics::{Bump, DynamicsConfig, GradePoint};
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::DriverInput;
use hexacue_dynamics::{Bicycle, BicycleState};
use hexacue_test_support::rides;

fn cruising(cfg: &DynamicsConfig) -> Bicycle {
    let mut b = Bicycle::new(cfg).expect("valid config");
    b.set_state(BicycleState {
        speed_mps: 6.0,
        ..BicycleState::default()
    });
    b
}

fn bench_step(c: &mut Criterion) {
    let input = DriverInput {
        steer_rad: 0.05,
        pedal_torque_nm: 20.0,
        brake: 0.0,
    };
    let level = DynamicsConfig::default();
    let mut hilly = DynamicsConfig::default();
    hilly.terrain.grade_points = (0..16)
        .map(|i| GradePoint {
            distance_m: 50.0 * f64::from(i),
            grade_percent: if i % 2 == 0 { 4.0 } else { -3.0 },
        })
        .collect();
    hilly.terrain.bumps = (0..32)
        .map(|i| Bump {
            start_m: 10.0 + 25.0 * f64::from(i),
            length_m: 2.0,
            height_m: 0.03,
        })
        .collect();
    hilly.terrain.undulation_amplitude_m = 0.02;

    for (name, cfg) in [("level", &level), ("hilly", &hilly)] {
        let mut bike = cruising(cfg);
        c.bench_function(&format!("dynamics step 20 ms ({name})"), |b| {
            b.iter(|| {
                // Keep the ride inside the profile and at cruising speed.
                if bike.state().distance_m > 700.0 || bike.state().speed_mps < 3.0 {
                    bike = cruising(cfg);
                }
                black_box(bike.step(black_box(&input), FRAME_PERIOD_S))
            })
        });
    }

    // The figure6 inputs, precomputed so that only the step is timed.
    let inputs: Vec<DriverInput> = rides::figure6_inputs(60.0);
    let mut bike = Bicycle::new(&level).expect("valid config");
    let mut frame = 0;
    c.bench_function("dynamics step 20 ms (figure6 ride average)", |b| {
        b.iter(|| {
            if frame == inputs.len() {
                frame = 0;
                bike.reset();
            }
            let m = bike.step(black_box(&inputs[frame]), FRAME_PERIOD_S);
            frame += 1;
            black_box(m)
        })
    });

    // From rest at full lock and full pedal until 3 m/s, then again.
    let pull = DriverInput {
        steer_rad: 0.7,
        pedal_torque_nm: 60.0,
        brake: 0.0,
    };
    let mut bike = Bicycle::new(&level).expect("valid config");
    c.bench_function(
        "dynamics step 20 ms (pull away at full lock 0-3 m/s)",
        |b| {
            b.iter(|| {
                if bike.state().speed_mps > 3.0 {
                    bike.reset();
                }
                black_box(bike.step(black_box(&pull), FRAME_PERIOD_S))
            })
        },
    );
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
