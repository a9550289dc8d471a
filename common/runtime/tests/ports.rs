//! Ports over real iceoryx2 shared memory, in one process: latest-wins
//! delivery, headers, sequence gaps, deadline waits, status history, the
//! control service and cleanup. Each test uses its own graph prefix.

use std::time::Duration;

use hexacue_common::wire::{
    ControlCommand, ControlResponse, DriverInput, ProcessStatus, StageKind, SupervisorState,
};
use hexacue_runtime::cleanup::{cleanup_dead_nodes, graph_files, remove_unused_domain};
use hexacue_runtime::control::{ControlClient, ControlServer};
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{FramePublisher, FrameSubscriber, Woken};
use hexacue_runtime::status::StatusReporter;
use hexacue_runtime::time::monotonic_ns;

const DEADLINE_NS: u64 = 25_000_000;
/// How long a wait for something already sent may take before the test
/// fails: a hang guard, not a timing verdict (it returns at once).
const HANG_GUARD_NS: u64 = 30_000_000_000;

fn prefix(tag: &str) -> String {
    format!("rt{}{}", std::process::id(), tag)
}

/// Removes the prefix's domain when dropped (after the test's nodes).
struct Domain(String);

impl Drop for Domain {
    fn drop(&mut self) {
        let _ = remove_unused_domain(&self.0);
    }
}

fn input(steer: f64) -> DriverInput {
    DriverInput {
        steer_rad: steer,
        ..DriverInput::default()
    }
}

#[test]
fn latest_wins_with_headers_and_gap_counting() {
    let p = prefix("a");
    {
        let g = Graph::join(&p, "t").expect("node");
        let mut sub = FrameSubscriber::<DriverInput>::create(&g, DEADLINE_NS).expect("sub");
        let mut publ = FramePublisher::<DriverInput>::create(&g, DEADLINE_NS).expect("pub");
        let origin = monotonic_ns();
        for seq in 0..5 {
            publ.publish(seq, origin + seq, input(seq as f64))
                .expect("send");
        }
        assert_eq!(
            sub.wait(Some(HANG_GUARD_NS)).expect("wait"),
            Woken::Notified
        );
        let f = sub.take_latest().expect("rx").expect("a frame");
        // Buffer of one with safe overflow: only the newest is left.
        assert_eq!(f.header.seq, 4);
        assert_eq!(f.value.steer_rad, 4.0);
        assert_eq!(f.header.origin_time_ns, origin + 4);
        assert!(f.header.publish_time_ns >= origin);
        assert!(f.fresh);
        assert_eq!(sub.take_latest().expect("rx"), None);
        // Notifications were drained: the next wait times out.
        assert_eq!(sub.wait(Some(2_000_000)).expect("wait"), Woken::Timeout);
        publ.publish(9, origin, input(9.0)).expect("send");
        publ.publish(9, origin, input(9.0)).expect("send");
        sub.wait(Some(HANG_GUARD_NS)).expect("wait");
        let f = sub.take_latest().expect("rx").expect("a frame");
        assert_eq!(f.header.seq, 9);
        assert_eq!(sub.received(), 2);
        // 0..3 were overwritten before the first read (the first frame seen is
        // the baseline); 5..8 were never sent.
        assert_eq!(sub.lost(), 4);
        assert_eq!(publ.sent(), 7);
    }
    let census = cleanup_dead_nodes(&p).expect("list");
    assert_eq!(census.alive, 0);
    // Only iceoryx2's persistent per-prefix node counter is left.
    assert_eq!(graph_files(&p).len(), 1, "{:?}", graph_files(&p));
    assert!(remove_unused_domain(&p).expect("remove"));
    assert!(graph_files(&p).is_empty(), "{:?}", graph_files(&p));
}

#[test]
fn a_wait_with_a_deadline_returns_after_it_not_before() {
    let p = prefix("b");
    let _cleanup = Domain(p.clone());
    let g = Graph::join(&p, "t").expect("node");
    let sub = FrameSubscriber::<DriverInput>::create(&g, DEADLINE_NS).expect("sub");
    let t0 = monotonic_ns();
    assert_eq!(sub.wait(Some(DEADLINE_NS)).expect("wait"), Woken::Timeout);
    let waited = monotonic_ns() - t0;
    assert!(waited >= DEADLINE_NS, "returned after {waited} ns");
    // A zero timeout must not block (SO_RCVTIMEO 0 would mean forever).
    assert_eq!(sub.wait(Some(0)).expect("wait"), Woken::Timeout);
}

#[test]
fn status_history_reaches_a_late_subscriber_and_control_round_trips() {
    let p = prefix("c");
    {
        let g = Graph::join(&p, "kin").expect("node");
        let mut rep = StatusReporter::create(&g, StageKind::Kinematics, 5).expect("status");
        rep.status_mut().frames_in = 42;
        rep.publish_now().expect("publish");
        let mut mon = FrameSubscriber::<ProcessStatus>::create_named(&g, "status/kin", 1, 16, None)
            .expect("monitor");
        // iceoryx2 hands the history to a new subscriber at the publisher's
        // next send: the late monitor then sees the old sample and the new.
        rep.status_mut().frames_in = 43;
        rep.publish_now().expect("publish");
        let mut seen = Vec::new();
        mon.drain(|f| seen.push(f.value.frames_in)).expect("rx");
        assert_eq!(seen, vec![42, 43]);
        rep.publish_now().expect("publish");
        let s = mon.take_latest().expect("rx").expect("a sample");
        assert_eq!(s.value.frames_in, 43);
        assert_eq!(s.value.stage, StageKind::Kinematics.code());

        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let p2 = p.clone();
        let worker = std::thread::spawn(move || {
            let g = Graph::join(&p2, "srv").expect("server node");
            let server = ControlServer::create(&g).expect("server");
            ready_tx.send(()).expect("signal ready");
            // Serve until the one request came (a hang guard, not a
            // timing verdict).
            let end = monotonic_ns() + 2 * HANG_GUARD_NS;
            let mut served = 0;
            while served == 0 && monotonic_ns() < end {
                served = server
                    .serve(|cmd| ControlResponse {
                        accepted: u32::from(cmd == Some(ControlCommand::Engage)),
                        state: SupervisorState::Engaging.code(),
                        ..ControlResponse::default()
                    })
                    .expect("serve");
                std::thread::sleep(Duration::from_millis(1));
            }
            served
        });
        ready_rx.recv().expect("server up");
        let client = ControlClient::create(&g).expect("client");
        let r = client
            .request(ControlCommand::Engage, Duration::from_nanos(HANG_GUARD_NS))
            .expect("answer");
        assert_eq!(r.accepted, 1);
        assert_eq!(r.state, SupervisorState::Engaging.code());
        assert_eq!(worker.join().expect("server thread"), 1);
    }
    assert!(remove_unused_domain(&p).expect("remove"));
    assert!(graph_files(&p).is_empty(), "{:?}", graph_files(&p));
}

#[test]
fn a_request_without_a_server_fails_with_a_clear_message() {
    let p = prefix("d");
    let _cleanup = Domain(p.clone());
    let g = Graph::join(&p, "ctl").expect("node");
    let client = ControlClient::create(&g).expect("client");
    let e = client
        .request(ControlCommand::Status, Duration::from_millis(50))
        .expect_err("no server");
    assert!(e.to_string().contains("no supervisor"), "{e}");
}

#[test]
fn the_graph_memory_is_read_by_a_restarted_servo() {
    use hexacue_common::wire::ServoMemory;
    use hexacue_runtime::memory::{read_servo, GraphMemory};
    let p = prefix("mem");
    let _domain = Domain(p.clone());
    let launcher = Graph::join(&p, "launcher").expect("node");
    // Without a launcher's memory a servo has none.
    {
        let servo = Graph::join(&p, "servo").expect("node");
        assert_eq!(read_servo(&servo).expect("read"), None);
    }
    let memory = GraphMemory::create(&launcher).expect("memory");
    let servo = Graph::join(&p, "servo").expect("node");
    assert_eq!(read_servo(&servo).expect("read").map(|m| m.valid), Some(0));
    let legs = [0.61, 0.62, 0.63, 0.64, 0.65, 0.66];
    memory.store_servo(ServoMemory {
        valid: 1,
        actual_leg_m: legs,
        stored_ns: 7,
        ..ServoMemory::default()
    });
    drop(servo);
    // Read again and again (a servo restarted many times).
    for k in 0..20 {
        let again = Graph::join(&p, &format!("servo{k}")).expect("node");
        let m = read_servo(&again).expect("read").expect("memory");
        assert_eq!((m.valid, m.actual_leg_m, m.stored_ns), (1, legs, 7));
    }
}

#[test]
fn no_file_of_the_graph_is_writable_by_group_or_others() {
    use std::os::unix::fs::PermissionsExt;
    let p = prefix("perm");
    let _domain = Domain(p.clone());
    let g = Graph::join(&p, "a").expect("join");
    let mut publ = FramePublisher::<DriverInput>::create(&g, 25_000_000).expect("pub");
    let mut sub = FrameSubscriber::<DriverInput>::create(&g, 25_000_000).expect("sub");
    publ.publish_origin(1, input(0.1)).expect("publish");
    let _ = sub.take_latest().expect("take");
    let second = Graph::join(&p, "b").expect("join again");
    let files = graph_files(&p);
    // iceoryx2 creates the management segment world-writable (0666):
    // it exists here, and the join took the bits off.
    let mgmt: Vec<_> = files
        .iter()
        .filter(|f| f.to_string_lossy().ends_with(".global_mgmt"))
        .collect();
    assert_eq!(mgmt.len(), 1, "{files:?}");
    let mode = std::fs::metadata(mgmt[0])
        .expect("mode")
        .permissions()
        .mode()
        & 0o777;
    assert_eq!(mode & 0o022, 0, "{} mode {mode:o}", mgmt[0].display());
    assert!(files.len() > 3, "{files:?}");
    let open = hexacue_runtime::perms::writable_by_others(&p);
    assert!(open.is_empty(), "writable by group or others: {open:?}");
    drop((publ, sub, second, g));
}
