//! hexacue node runtime: what the processes of the graph share on top of
//! iceoryx2 0.10 (a library; the processes are `hexacue node <stage>`).
//!
//! - [`graph`]: the graph prefix (iceoryx2 file prefix + service-name root)
//!   and a process's node.
//! - [`ports`]: [`FramePublisher`](ports::FramePublisher) (loan, write in
//!   place, stamp [`FrameHeader`](hexacue_common::wire::FrameHeader), send,
//!   notify, count `MissedDeadline`) and the "latest wins"
//!   [`FrameSubscriber`](ports::FrameSubscriber) with its listener.
//! - [`deadline`]: per-link deadline monitoring (period + grace, then every
//!   period), pure logic.
//! - [`time`]: CLOCK_MONOTONIC and the absolute 20 ms
//!   [`FrameClock`](time::FrameClock) (`clock_nanosleep` + `TIMER_ABSTIME`).
//! - [`status`]: the per-process status topic.
//! - [`control`]: the supervisor's control service (request-response).
//! - [`params`]: the washout's live-parameter service (request-response).
//! - [`cleanup`]: stale resources of dead nodes, the files of a graph.
//! - [`rt`]: SCHED_FIFO, affinity, mlockall, parent-death signal.
//! - [`signals`]: SIGINT/SIGTERM through a signalfd.
//! - [`memory`]: the graph's memory across restarts (a blackboard).
//! - [`process`]: common options and start-up of a process.
//! - [`stage`]: the loop of a one-in, one-out event-driven stage.
//!
//! Nothing in a loop allocates, locks or formats: the ports copy fixed-size
//! `#[repr(C)]` values, waits use the listener's socket timeout, counters
//! are plain integers.
//!
//! ```no_run
//! use hexacue_common::wire::DriverInput;
//! use hexacue_runtime::{graph::Graph, ports::FramePublisher};
//! let graph = Graph::join("example", "input").unwrap();
//! let mut publisher = FramePublisher::<DriverInput>::create(&graph, 25_000_000).unwrap();
//! publisher.publish(0, 0, DriverInput::default()).unwrap();
//! ```

pub mod cleanup;
pub mod control;
pub mod deadline;
pub mod error;
pub mod graph;
pub mod memory;
pub mod params;
pub mod perms;
pub mod ports;
pub mod process;
pub mod rt;
pub mod signals;
pub mod stage;
pub mod status;
pub mod time;

pub use error::{IoxError, RuntimeError};
