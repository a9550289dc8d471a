//! `Washout::step` allocates nothing: a counting global allocator (this test
//! binary only) sees no allocation across many frames in both modes.

// Implementing `GlobalAlloc` needs `unsafe impl`; it only forwards to the
// system allocator.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use hexacue_common::config::kinematics::KinematicsConfig;
use hexacue_common::constants::{FRAME_PERIOD_S as DT, GRAVITY_MPS2 as G};
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutConfig, WashoutMode};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Count only on the thread under test (the harness allocates too).
    static TRACKING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if TRACKING.with(|t| t.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    // Positive control: the counter sees an allocation on this thread.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    TRACKING.with(|t| t.set(true));
    let v: Vec<u64> = Vec::with_capacity(16);
    TRACKING.with(|t| t.set(false));
    drop(std::hint::black_box(v));
    assert_eq!(
        ALLOCATIONS.load(Ordering::SeqCst) - before,
        1,
        "the counter counts"
    );

    for mode in [WashoutMode::Fixed, WashoutMode::Fuzzy] {
        let cfg = WashoutConfig {
            mode,
            ..WashoutConfig::default()
        };
        let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("default rig");
        let mut w = Washout::new(&cfg, rig, DT).expect("valid config");
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        TRACKING.with(|t| t.set(true));
        let mut sum = 0.0;
        for k in 0..2000 {
            let t = k as f64 * DT;
            let o = w.step(
                &[
                    2.0 * (0.5 * t).sin(),
                    1.5 * (0.3 * t).cos(),
                    G + 0.5 * (1.1 * t).sin(),
                ],
                &[0.1 * (0.7 * t).sin(), 0.05, -0.2 * (0.2 * t).cos()],
            );
            sum += o.pose.x_m + o.tuning.w_hpf_d_rad_s[0];
        }
        // Far past the workspace, with steps: the stage scales, limits the
        // legs and solves the forward kinematics.
        for k in 0..400 {
            let s = if (k / 25) % 2 == 0 { 1.0 } else { -1.0 };
            let o = w.step(&[12.0 * s, -9.0 * s, G], &[2.0 * s, 0.0, 2.5 * s]);
            sum += o.pose.yaw_rad;
        }
        let (limited, _) = w.workspace_counters();
        assert!(limited > 0, "{mode:?}: the leg limits acted");
        w.reset();
        TRACKING.with(|t| t.set(false));
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert!(sum.is_finite());
        assert_eq!(
            after - before,
            0,
            "{mode:?}: step allocated {} times",
            after - before
        );
    }
}
