//! One frame of the safety supervisor in running: validate the pose, inverse
//! kinematics, state machine, limit filter.

#![allow(missing_docs)] // criterion_group! generates an undocumented fn

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hexacue_common::config::Config;
use hexacue_common::wire::{ControlCommand, ServoFeedback, SupervisorState};
use hexacue_common::Pose;
use hexacue_kinematics::supervisor::{Supervisor, SupervisorInput};
use hexacue_kinematics::StewartPlatform;

fn pose(k: u64) -> Pose {
    let t = k as f64 * 0.02;
    Pose {
        x_m: 0.04 * (0.7 * t).sin(),
        pitch_rad: 0.04 * (0.4 * t).cos(),
        roll_rad: 0.05 * (0.6 * t).sin(),
        ..Pose::NEUTRAL
    }
}

fn bench(c: &mut Criterion) {
    let cfg = Config::default();
    let rig = StewartPlatform::new(&cfg.kinematics).expect("rig");
    let mut sup = Supervisor::new(&cfg.graph, rig).expect("supervisor");
    sup.control(ControlCommand::Engage);
    let mut fb = ServoFeedback {
        statusword: [0x0027; 6],
        ..ServoFeedback::default()
    };
    let mut k = 0u64;
    // Engage with an ideal servo until running.
    while sup.state() != SupervisorState::Running && k < 10_000 {
        let p = pose(k);
        let out = sup.check(&SupervisorInput {
            frames: 1,
            command: Some(&p),
            missed: 0,
            feedback: Some(&fb),
            feedback_lost: false,
        });
        fb.actual_leg_m = out.legs_m;
        k += 1;
    }
    c.bench_function("supervisor check (running)", |b| {
        b.iter(|| {
            k += 1;
            let p = pose(k);
            black_box(sup.check(&SupervisorInput {
                frames: 1,
                command: Some(&p),
                missed: 0,
                feedback: Some(&fb),
                feedback_lost: false,
            }))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
