//! `Bicycle::step` must not allocate: a counting global allocator proves it
//! (a separate test binary, so no other test shares the allocator).

// A global allocator needs `unsafe impl`; it only forwards to `System`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use hexacue_common::config::dynamics::{Bump, DynamicsConfig, GradePoint};
use hexacue_common::wire::DriverInput;
use hexacue_dynamics::{Bicycle, BicycleState};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// Forwards to the system allocator and counts the allocations.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    let mut cfg = DynamicsConfig::default();
    cfg.terrain.grade_points = vec![
        GradePoint {
            distance_m: 0.0,
            grade_percent: 2.0,
        },
        GradePoint {
            distance_m: 30.0,
            grade_percent: -2.0,
        },
    ];
    cfg.terrain.bumps = vec![Bump {
        start_m: 5.0,
        length_m: 1.0,
        height_m: 0.02,
    }];
    let mut bike = Bicycle::new(&cfg).expect("valid config");
    bike.set_state(BicycleState {
        speed_mps: 5.0,
        ..BicycleState::default()
    });
    let inputs = [
        DriverInput {
            steer_rad: 0.1,
            pedal_torque_nm: 20.0,
            brake: 0.0,
        },
        DriverInput {
            steer_rad: f64::NAN,
            pedal_torque_nm: -1.0,
            brake: 3.0,
        },
        DriverInput {
            steer_rad: -0.2,
            pedal_torque_nm: 0.0,
            brake: 1.0,
        },
    ];
    // The counter works: a Box is seen.
    let probe = ALLOCATIONS.load(Ordering::Relaxed);
    std::hint::black_box(Box::new(1.0f64));
    assert!(ALLOCATIONS.load(Ordering::Relaxed) > probe);

    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for i in 0..600 {
        std::hint::black_box(bike.step(&inputs[i % 3], 0.02));
    }
    // A capsize at full lock and full pedal: slide, fall, lie, ride on.
    let lock = DriverInput {
        steer_rad: 0.8,
        pedal_torque_nm: 250.0,
        brake: 0.0,
    };
    for _ in 0..600 {
        std::hint::black_box(bike.step(&lock, 0.02));
    }
    std::hint::black_box(bike.energy());
    bike.restart();
    bike.reset();
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(
        bike.status().falls >= 1,
        "the ride fell: {:?}",
        bike.status()
    );
    assert_eq!(after - before, 0, "step allocated");
}
