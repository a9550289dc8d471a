//! The launcher's view of the running graph: the newest status of every
//! process, the supervisor's transitions with their times, and the
//! end-to-end latency of every frame that reached the servo emulator
//! (servo feedback publish time − the frame's origin time at the input
//! reader), read from the topics without disturbing them (deeper buffers,
//! no listeners).

use std::time::Duration;

use anyhow::Result;
use hexacue_common::wire::{
    status_service, ControlCommand, ControlResponse, DriverInput, EventKind, GraphEvent,
    ProcessStatus, ServoFeedback, StageKind, SupervisorState, Topic,
};
use hexacue_runtime::control::ControlClient;
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{FramePublisher, FrameSubscriber, MONITOR_BUFFER};
use hexacue_runtime::time::monotonic_ns;

/// One supervisor transition.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Transition {
    /// Seconds since the launcher started the graph.
    pub t_s: f64,
    /// State before.
    pub from: &'static str,
    /// State after.
    pub to: &'static str,
}

/// A process's status stream.
#[derive(Debug)]
pub struct Watched {
    /// Process name.
    pub name: String,
    sub: FrameSubscriber<ProcessStatus>,
    /// Newest status.
    pub latest: Option<ProcessStatus>,
    /// When the newest status was published, ns.
    pub latest_ns: u64,
}

/// The monitor.
#[derive(Debug)]
pub struct Monitor {
    graph: Graph,
    /// Status streams, in launch order.
    pub watched: Vec<Watched>,
    feedback: FrameSubscriber<ServoFeedback>,
    last_feedback_seq: Option<u64>,
    input: FrameSubscriber<DriverInput>,
    /// Latency of every fresh frame that reached the servo, ns.
    pub latencies_ns: Vec<u64>,
    /// Supervisor transitions.
    pub transitions: Vec<Transition>,
    supervisor: Option<u32>,
    control: ControlClient,
    events: FramePublisher<GraphEvent>,
    start_ns: u64,
}

impl Monitor {
    /// Join graph `prefix` and watch the processes `names`.
    pub fn new(prefix: &str, names: &[String], start_ns: u64) -> Result<Monitor> {
        let graph = Graph::join(prefix, &format!("launcher{}", std::process::id()))?;
        let mut watched = Vec::new();
        for n in names {
            watched.push(Watched {
                name: n.clone(),
                sub: FrameSubscriber::create_named(
                    &graph,
                    &status_service(n),
                    1,
                    MONITOR_BUFFER,
                    None,
                )?,
                latest: None,
                latest_ns: 0,
            });
        }
        let feedback =
            FrameSubscriber::create_named(&graph, ServoFeedback::SERVICE, 0, MONITOR_BUFFER, None)?;
        let input =
            FrameSubscriber::create_named(&graph, DriverInput::SERVICE, 0, MONITOR_BUFFER, None)?;
        let control = ControlClient::create(&graph)?;
        let events = FramePublisher::create_named(&graph, GraphEvent::SERVICE, 1, None)?;
        Ok(Monitor {
            events,
            input,
            graph,
            watched,
            feedback,
            last_feedback_seq: None,
            latencies_ns: Vec::with_capacity(1 << 16),
            transitions: Vec::new(),
            supervisor: None,
            control,
            start_ns,
        })
    }

    /// The monitor's node on the graph.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Drain every stream.
    pub fn poll(&mut self) -> Result<()> {
        let start = self.start_ns;
        for w in &mut self.watched {
            let mut samples = Vec::new();
            w.sub.drain(|f| samples.push(f))?;
            for f in samples {
                if f.value.stage == StageKind::Kinematics.code()
                    && self.supervisor != Some(f.value.supervisor_state)
                {
                    let name = |c: Option<u32>| {
                        c.and_then(SupervisorState::from_code)
                            .map_or("start", |s| s.name())
                    };
                    if self.supervisor.is_some()
                        || f.value.supervisor_state != SupervisorState::Parked.code()
                    {
                        self.transitions.push(Transition {
                            t_s: f.header.publish_time_ns.saturating_sub(start) as f64 * 1e-9,
                            from: name(self.supervisor),
                            to: name(Some(f.value.supervisor_state)),
                        });
                    }
                    self.supervisor = Some(f.value.supervisor_state);
                }
                w.latest = Some(f.value);
                w.latest_ns = f.header.publish_time_ns;
            }
        }
        let mut lat = Vec::new();
        let last = &mut self.last_feedback_seq;
        self.feedback.drain(|f| {
            let h = f.header;
            if h.origin_time_ns != 0 && *last != Some(h.seq) {
                *last = Some(h.seq);
                lat.push(h.publish_time_ns.saturating_sub(h.origin_time_ns));
            }
        })?;
        self.latencies_ns.extend(lat);
        self.input.drain(|_| {})?;
        Ok(())
    }

    /// Distinct frames the input reader published since the monitor
    /// started (counted on the topic itself).
    pub fn input_frames(&self) -> u64 {
        self.input.received()
    }

    /// Newest status of `name`.
    pub fn status(&self, name: &str) -> Option<&ProcessStatus> {
        self.watched
            .iter()
            .find(|w| w.name == name)
            .and_then(|w| w.latest.as_ref())
    }

    /// Newest status of the first process running `stage`.
    pub fn stage(&self, stage: StageKind) -> Option<&ProcessStatus> {
        self.watched
            .iter()
            .filter_map(|w| w.latest.as_ref())
            .find(|s| s.stage == stage.code())
    }

    /// The supervisor's state as last reported.
    pub fn supervisor_state(&self) -> Option<SupervisorState> {
        self.supervisor.and_then(SupervisorState::from_code)
    }

    /// Send a control command.
    pub fn control(&self, cmd: ControlCommand, timeout: Duration) -> Result<ControlResponse> {
        Ok(self.control.request(cmd, timeout)?)
    }

    /// Publish a graph event (a restart, an exit) on the `events` topic,
    /// which recordings keep and `hexacue report` marks.
    pub fn event(&mut self, kind: EventKind, text: &str) {
        let seq = self.events.sent() + 1;
        if let Err(e) = self.events.publish(seq, 0, GraphEvent::new(kind, text)) {
            tracing::warn!(error = %e, "cannot publish a graph event");
        }
    }

    /// Seconds since start.
    pub fn elapsed_s(&self) -> f64 {
        monotonic_ns().saturating_sub(self.start_ns) as f64 * 1e-9
    }
}
