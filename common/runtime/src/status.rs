//! Status publishing: every process reports its [`ProcessStatus`] on
//! `<prefix>/status/<name>`, every `status_every_frames` frames and at once
//! when its state, supervisor state or fault changes or a deadline is missed.
//! The topic keeps a history of one sample, so a monitor that connects late
//! (`hexacue ctl status`) gets the newest status at once. Status topics are
//! polled by monitors, so they have no event service.

use hexacue_common::wire::{status_service, ProcessState, ProcessStatus, StageKind};

use crate::error::RuntimeError;
use crate::graph::Graph;
use crate::ports::FramePublisher;

/// Keeps and publishes one process's status.
#[derive(Debug)]
pub struct StatusReporter {
    publisher: FramePublisher<ProcessStatus>,
    status: ProcessStatus,
    every: u32,
    frames_since: u32,
    seq: u64,
    published: ProcessStatus,
}

impl StatusReporter {
    /// Reporter of the process `graph.name()` running `stage`, publishing
    /// every `every_frames` frames.
    pub fn create(
        graph: &Graph,
        stage: StageKind,
        every_frames: u32,
    ) -> Result<Self, RuntimeError> {
        let publisher =
            FramePublisher::create_named(graph, &status_service(graph.name()), 1, None)?;
        let status = ProcessStatus {
            stage: stage.code(),
            state: ProcessState::Starting.code(),
            ..ProcessStatus::default()
        };
        Ok(StatusReporter {
            publisher,
            status,
            every: every_frames.max(1),
            frames_since: 0,
            seq: 0,
            published: ProcessStatus::default(),
        })
    }

    /// The status being built (update the counters in place).
    pub fn status_mut(&mut self) -> &mut ProcessStatus {
        &mut self.status
    }

    /// The status being built.
    pub fn status(&self) -> &ProcessStatus {
        &self.status
    }

    /// Copy how the process's waits went into the status.
    pub fn set_wait_stats(&mut self, w: crate::ports::WaitStats) {
        self.status.stalls = w.stalls;
        self.status.longest_stall_ns = w.longest_stall_ns;
        self.status.interrupted_waits = w.interrupted;
    }

    /// Set the process state.
    pub fn set_state(&mut self, state: ProcessState) {
        self.status.state = state.code();
    }

    /// End of a frame: publish when the cadence is due, when a state or fault
    /// changed, or when a new deadline miss was counted.
    pub fn frame_done(&mut self) -> Result<(), RuntimeError> {
        self.frames_since += 1;
        let s = &self.status;
        let p = &self.published;
        let changed = s.state != p.state
            || s.supervisor_state != p.supervisor_state
            || s.fault != p.fault
            || s.deadline_misses != p.deadline_misses
            || s.feedback_misses != p.feedback_misses
            || s.stalls != p.stalls;
        if changed || self.frames_since >= self.every {
            self.publish_now()?;
        }
        Ok(())
    }

    /// Status samples published so far.
    pub fn published(&self) -> u64 {
        self.seq
    }

    /// Publish the current status now.
    pub fn publish_now(&mut self) -> Result<(), RuntimeError> {
        self.frames_since = 0;
        self.seq += 1;
        self.published = self.status;
        self.publisher.publish(self.seq, 0, self.status).map(|_| ())
    }
}
