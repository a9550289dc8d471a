//! Nothing on the washout's per-frame path allocates: `Washout::step` in
//! both modes, and one wake-up of the real process loop
//! ([`WashoutNode::frame`]) over iceoryx2, where iceoryx2's own one
//! allocation per loaned sample is all there is.

use hexacue_common::alloc::count_allocations;
use hexacue_common::config::kinematics::KinematicsConfig;
use hexacue_common::config::Config;
use hexacue_common::constants::{FRAME_PERIOD_S as DT, GRAVITY_MPS2 as G};
use hexacue_common::wire::VehicleMotion;
use hexacue_kinematics::StewartPlatform;
use hexacue_runtime::ports::FramePublisher;
use hexacue_runtime::time::monotonic_ns;
use hexacue_test_support::{
    assert_allocator_counts, assert_frames_allocate_only_loans, LoanCount, StageUnderTest,
};
use hexacue_washout::node::{NodeArgs, WashoutNode};
use hexacue_washout::{Washout, WashoutConfig, WashoutMode};

fn motion(k: u64) -> ([f64; 3], [f64; 3]) {
    let t = k as f64 * DT;
    (
        [
            2.0 * (0.5 * t).sin(),
            1.5 * (0.3 * t).cos(),
            G + 0.5 * (1.1 * t).sin(),
        ],
        [0.1 * (0.7 * t).sin(), 0.05, -0.2 * (0.2 * t).cos()],
    )
}

#[test]
fn step_does_not_allocate() {
    assert_allocator_counts();
    for mode in [WashoutMode::Fixed, WashoutMode::Fuzzy, WashoutMode::Mpc] {
        let cfg = WashoutConfig {
            mode,
            ..WashoutConfig::default()
        };
        let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("default rig");
        let mut w = Washout::new(&cfg, rig, DT).expect("valid config");
        let (n, sum) = count_allocations(|| {
            let mut sum = 0.0;
            for k in 0..2000 {
                let (f, w_) = motion(k);
                let o = w.step(&f, &w_);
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
            if mode == WashoutMode::Mpc {
                // The plan keeps to the leg limits; it was solved each frame.
                let solves = w.mpc_stats().map_or(0, |s| s.solves);
                assert_eq!(solves, 2400, "{mode:?}: solved");
            } else {
                assert!(limited > 0, "{mode:?}: the leg limits acted");
            }
            w.reset();
            sum
        });
        assert!(sum.is_finite());
        assert_eq!(n, 0, "{mode:?}: step allocated {n} times");
    }
}

#[test]
fn a_frame_of_the_process_loop_allocates_only_iceoryx2_loans() {
    process_loop_allocates_only_loans("wo", Config::default());
}

#[test]
fn a_frame_of_the_process_loop_in_mpc_mode_allocates_only_iceoryx2_loans() {
    let mut cfg = Config::default();
    cfg.washout.mode = WashoutMode::Mpc;
    process_loop_allocates_only_loans("wompc", cfg);
}

fn process_loop_allocates_only_loans(name: &str, cfg: Config) {
    assert_allocator_counts();
    let stage = StageUnderTest::new(name);
    let mut upstream =
        FramePublisher::<VehicleMotion>::create(&stage.graph, cfg.graph.deadline_ns())
            .expect("publisher");
    let args = NodeArgs {
        process: stage.process_args(),
    };
    let mut node = WashoutNode::new(cfg, &args).expect("washout node");
    let mut frame = |node: &mut WashoutNode, seq: u64| {
        let (f, w) = motion(seq);
        // Every 50th frame is implausible: the guard's path is per-frame too.
        let f = if seq % 50 == 7 { [f64::NAN; 3] } else { f };
        let m = VehicleMotion {
            specific_force_mps2: f,
            angular_velocity_rad_s: w,
            ..VehicleMotion::default()
        };
        upstream.publish(seq, monotonic_ns(), m).expect("send");
        node.frame().expect("frame");
    };
    assert_frames_allocate_only_loans(
        &mut node,
        LoanCount {
            upstream_loans_per_frame: 1,
            ..LoanCount::default()
        },
        |_| {},
        &mut frame,
        WashoutNode::samples_sent,
    );
}
