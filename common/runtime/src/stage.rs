//! The loop of an event-driven stage with one upstream and one downstream
//! link (dynamics, washout): woken by the upstream's notification, it
//! computes and publishes at once; silence is counted as deadline misses.

use hexacue_common::constants::FRAME_PERIOD_NS;
use hexacue_common::wire::{ProcessState, Topic};

use crate::deadline::LinkDeadline;
use crate::error::RuntimeError;
use crate::ports::{Frame, FramePublisher, FrameSubscriber};
use crate::process::Started;
use crate::time::monotonic_ns;

/// How long a stage waits while its upstream link is not up yet before it
/// checks for a stop request again, ns.
pub const IDLE_TICK_NS: u64 = 50_000_000;

/// Per-frame bookkeeping shared by the stage loops.
#[derive(Debug, Clone, Default)]
pub struct FrameStats {
    /// Largest latency seen, ns.
    pub max_latency_ns: u64,
}

impl FrameStats {
    /// Record a published frame: latency since origin and whether the
    /// processing (`started_ns` → `published_ns`) overran the period.
    pub fn published(
        &mut self,
        started: &mut Started,
        origin_ns: u64,
        woke_ns: u64,
        published_ns: u64,
    ) {
        let latency = published_ns.saturating_sub(origin_ns);
        self.max_latency_ns = self.max_latency_ns.max(latency);
        let s = started.status.status_mut();
        s.frames_out += 1;
        s.last_latency_ns = latency;
        s.max_latency_ns = self.max_latency_ns;
        if published_ns.saturating_sub(woke_ns) > FRAME_PERIOD_NS {
            s.overruns += 1;
        }
    }
}

/// The ports and bookkeeping of a one-in, one-out stage; [`Transform::frame`]
/// is one wake-up of its loop (what the allocation tests count).
#[derive(Debug)]
pub struct Transform<In: Topic, Out: Topic> {
    sub: FrameSubscriber<In>,
    publ: FramePublisher<Out>,
    link: LinkDeadline,
    stats: FrameStats,
}

impl<In: Topic, Out: Topic> Transform<In, Out> {
    /// Subscribe to `In::SERVICE` and publish on `Out::SERVICE` with the
    /// graph's link deadline.
    pub fn create(started: &Started) -> Result<Self, RuntimeError> {
        let deadline_ns = started.cfg.graph.deadline_ns();
        let mut sub = FrameSubscriber::<In>::create(&started.graph, deadline_ns)?;
        sub.set_stall_threshold_ns(started.cfg.graph.stall_threshold_ns());
        Ok(Transform {
            sub,
            publ: FramePublisher::<Out>::create(&started.graph, deadline_ns)?,
            link: LinkDeadline::new(deadline_ns, FRAME_PERIOD_NS),
            stats: FrameStats::default(),
        })
    }

    /// One wake-up: wait for the upstream's notification (at most until the
    /// link's next deadline), turn a fresh frame into one downstream frame
    /// with the same sequence number and origin time, count misses, report.
    pub fn frame(
        &mut self,
        started: &mut Started,
        step: &mut impl FnMut(&Frame<In>) -> Out,
    ) -> Result<(), RuntimeError> {
        let now = monotonic_ns();
        self.sub
            .wait(Some(self.link.timeout_ns(now).unwrap_or(IDLE_TICK_NS)))?;
        let woke = monotonic_ns();
        if let Some(frame) = self.sub.take_latest()? {
            if frame.fresh {
                self.link.arrived(woke);
                let out = step(&frame);
                let out = if started.poisoned() {
                    out.poisoned()
                } else {
                    out
                };
                let published =
                    self.publ
                        .publish(frame.header.seq, frame.header.origin_time_ns, out)?;
                self.stats
                    .published(started, frame.header.origin_time_ns, woke, published);
                started.status.frame_timing(
                    frame.header.seq,
                    woke.saturating_sub(frame.header.publish_time_ns),
                    published.saturating_sub(woke),
                    published,
                );
                started.status.set_state(ProcessState::Running);
            }
        }
        if self.link.poll(monotonic_ns()) > 0 {
            started.status.set_state(ProcessState::Starved);
        }
        let s = started.status.status_mut();
        s.frames_in = self.sub.received();
        s.frames_lost = self.sub.lost();
        s.deadline_misses = self.link.misses();
        s.late_notifies = self.publ.late_notifies();
        started.status.set_wait_stats(self.sub.wait_stats());
        started.status.frame_done()
    }

    /// Samples published downstream so far.
    pub fn published(&self) -> u64 {
        self.publ.sent()
    }
}

/// Run `In → Out` until a termination request: each fresh upstream frame is
/// turned into one downstream frame with the same sequence number and
/// origin time.
pub fn run_transform<In: Topic, Out: Topic>(
    started: &mut Started,
    mut step: impl FnMut(&Frame<In>) -> Out,
) -> Result<(), RuntimeError> {
    let mut t = Transform::<In, Out>::create(started)?;
    started.ready()?;
    while started.keep_running()? {
        t.frame(started, &mut step)?;
    }
    started.stopping();
    Ok(())
}
