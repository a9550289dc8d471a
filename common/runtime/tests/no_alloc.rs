//! The per-frame path of a stage allocates nothing of its own: one wake-up
//! of the real one-in, one-out stage loop ([`Transform::frame`]: wait on the
//! listener, take the latest sample, publish — loan, write, send, notify —,
//! deadline bookkeeping, status cadence), counted over 300 frames after a
//! warm-up.
//!
//! iceoryx2 0.10 itself allocates exactly one small block per loaned sample
//! (`ChunkMutSharedState::new` wraps the sample's state in an `Rc`; glibc
//! serves it from the thread cache without a lock or a syscall). The test
//! pins that down: allocations == loans, so anything of ours shows up.

use hexacue_common::alloc::count_allocations;
use hexacue_common::config::Config;
use hexacue_common::wire::{DriverInput, StageKind, VehicleMotion};
use hexacue_runtime::cleanup::remove_unused_domain;
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::FramePublisher;
use hexacue_runtime::process::{start, ProcessArgs};
use hexacue_runtime::stage::Transform;
use hexacue_runtime::time::monotonic_ns;

#[test]
fn a_stage_frame_allocates_only_iceoryx2_loans() {
    let (n, b) = count_allocations(|| Box::new(std::hint::black_box(1u8)));
    assert!(n >= 1, "the counting allocator counts");
    drop(b);
    let prefix = format!("na{}", std::process::id());
    {
        let cfg = Config::default();
        let g = Graph::join(&prefix, "upstream").expect("node");
        let mut upstream =
            FramePublisher::<DriverInput>::create(&g, cfg.graph.deadline_ns()).expect("pub");
        let args = ProcessArgs {
            prefix: prefix.clone(),
            ..ProcessArgs::default()
        };
        let mut started = start(cfg, &args, StageKind::Dynamics).expect("start");
        let mut stage = Transform::<DriverInput, VehicleMotion>::create(&started).expect("ports");
        started.ready().expect("ready");
        let mut step = |_: &_| VehicleMotion::default();
        let mut frame = |seq: u64, started: &mut _| {
            upstream
                .publish(seq, monotonic_ns(), DriverInput::default())
                .expect("send");
            stage.frame(started, &mut step).expect("frame");
        };
        for seq in 0..20 {
            frame(seq, &mut started);
        }
        let before = started.status.published();
        let (allocations, ()) = count_allocations(|| {
            for seq in 20..320 {
                frame(seq, &mut started);
            }
        });
        // Our upstream's 300 loans, the stage's 300 and its status samples.
        let loans = 600 + started.status.published() - before;
        assert_eq!(
            allocations, loans,
            "allocations besides iceoryx2's one per loan"
        );
        assert!(!started.stop_requested());
    }
    let _ = remove_unused_domain(&prefix);
}
