//! Frame ports: a publisher that loans, writes in place, stamps the header,
//! sends and notifies; a "latest wins" subscriber whose listener the stage
//! waits on.
//!
//! Every link is two iceoryx2 services of the same name: publish-subscribe
//! for the samples (payload `T`, user header [`FrameHeader`]) and an event
//! service whose notification wakes the consumer (a sample alone wakes
//! nobody). The event service carries the link's deadline (period + grace),
//! so a late `notify()` returns `Err(MissedDeadline)`: it is counted in
//! [`FramePublisher::late_notifies`], never propagated. Subscribers of
//! stages use a buffer of one sample with safe overflow, so a new sample
//! replaces an unread one and nothing queues stale frames; monitors (the
//! launcher, tests, `hexacue ctl`) may ask for a deeper buffer.

use core::sync::atomic::{AtomicU64, Ordering};
use core::time::Duration;

use hexacue_common::wire::{FrameHeader, Topic};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::{Notifier, NotifierNotifyError};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::error::RuntimeError;
use crate::graph::Graph;
use crate::time::monotonic_ns;

/// Deepest subscriber buffer any port of a frame or status topic may ask for.
pub const MONITOR_BUFFER: usize = 64;
/// Subscribers per topic (stage, launcher, ctl, tests, a recorder, …).
pub const MAX_SUBSCRIBERS: usize = 8;
/// Publishers per topic: one writer, plus one slot so a restarted writer
/// can join before iceoryx2 has cleaned up a dead predecessor.
pub const MAX_PUBLISHERS: usize = 2;
/// Nodes per service.
pub const MAX_NODES: usize = 16;

/// iceoryx2 operations of this process that allocate inside iceoryx2 0.10:
/// every sample loan (frame, status and timing samples, control and
/// parameter responses: `ChunkMutSharedState::new` wraps the sample's state
/// in an `Rc`) and every request a server receives (`Server::receive` makes
/// an `Arc` loan counter). The allocation counts of a process are judged
/// against this ([`loans`]).
static LOANS: AtomicU64 = AtomicU64::new(0);

/// Count one iceoryx2 loan (every `loan_uninit`/`send_copy` of ours).
#[inline]
pub fn note_loan() {
    LOANS.fetch_add(1, Ordering::Relaxed);
}

/// iceoryx2 sample loans this process made so far.
pub fn loans() -> u64 {
    LOANS.load(Ordering::Relaxed)
}

/// One received sample: header and payload, copied out of shared memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame<T> {
    /// Sequence and timestamps.
    pub header: FrameHeader,
    /// The payload.
    pub value: T,
    /// False when its sequence number repeats the previous frame's (a
    /// producer re-sending on a hold tick) or when it carries no frame at
    /// all (origin time 0: a tick before the first frame).
    pub fresh: bool,
}

type Pub<T> = Publisher<ipc::Service, T, FrameHeader>;
type Sub<T> = Subscriber<ipc::Service, T, FrameHeader>;

fn open_pubsub<T: Topic>(
    graph: &Graph,
    suffix: &str,
    history: usize,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, FrameHeader>,
    RuntimeError,
> {
    open_pubsub_sized(graph, suffix, history, MONITOR_BUFFER)
}

fn open_pubsub_sized<T: Topic>(
    graph: &Graph,
    suffix: &str,
    history: usize,
    max_buffer: usize,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, FrameHeader>,
    RuntimeError,
> {
    let name = graph.service_name(suffix)?;
    graph
        .node()
        .service_builder(&name)
        .publish_subscribe::<T>()
        .user_header::<FrameHeader>()
        .history_size(history)
        .subscriber_max_buffer_size(max_buffer)
        .enable_safe_overflow(true)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| RuntimeError::setup(format!("open publish-subscribe service {name}"), e))
}

fn open_event(
    graph: &Graph,
    suffix: &str,
    deadline_ns: u64,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, RuntimeError> {
    let name = graph.service_name(suffix)?;
    graph
        .node()
        .service_builder(&name)
        .event()
        .deadline(Duration::from_nanos(deadline_ns))
        .max_notifiers(MAX_PUBLISHERS)
        .max_listeners(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| RuntimeError::setup(format!("open event service {name}"), e))
}

/// Publisher of one frame topic with its notifier.
#[derive(Debug)]
pub struct FramePublisher<T: Topic> {
    publisher: Pub<T>,
    notifier: Option<Notifier<ipc::Service>>,
    sent: u64,
    late_notifies: u64,
    notify_errors: u64,
}

impl<T: Topic> FramePublisher<T> {
    /// Publisher on `T::SERVICE` whose event service has `deadline_ns`.
    pub fn create(graph: &Graph, deadline_ns: u64) -> Result<Self, RuntimeError> {
        Self::create_named(graph, T::SERVICE, 0, Some(deadline_ns))
    }

    /// Publisher on `suffix` with `history` samples for late subscribers;
    /// `deadline_ns: None` publishes without notifying (polled topics such
    /// as status).
    pub fn create_named(
        graph: &Graph,
        suffix: &str,
        history: usize,
        deadline_ns: Option<u64>,
    ) -> Result<Self, RuntimeError> {
        let service = open_pubsub::<T>(graph, suffix, history)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| RuntimeError::setup(format!("create publisher on {suffix}"), e))?;
        let notifier = match deadline_ns {
            Some(d) => Some(
                open_event(graph, suffix, d)?
                    .notifier_builder()
                    .create()
                    .map_err(|e| RuntimeError::setup(format!("create notifier on {suffix}"), e))?,
            ),
            None => None,
        };
        Ok(FramePublisher {
            publisher,
            notifier,
            sent: 0,
            late_notifies: 0,
            notify_errors: 0,
        })
    }

    /// Publisher of a "newest only" topic on `suffix` (history 1, every
    /// subscriber keeps one sample, no notification): a large sample that
    /// monitors poll, such as a process's timing, with a small data segment.
    /// Subscribers open it with [`FrameSubscriber::create_latest_only`].
    pub fn create_latest_only(graph: &Graph, suffix: &str) -> Result<Self, RuntimeError> {
        let service = open_pubsub_sized::<T>(graph, suffix, 1, 1)?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| RuntimeError::setup(format!("create publisher on {suffix}"), e))?;
        Ok(FramePublisher {
            publisher,
            notifier: None,
            sent: 0,
            late_notifies: 0,
            notify_errors: 0,
        })
    }

    /// Loan a sample, write `value` into shared memory, stamp the header
    /// (`seq`, `origin_time_ns`, publish time = now), send, notify. Returns
    /// the publish time. No allocation, no lock.
    pub fn publish(
        &mut self,
        seq: u64,
        origin_time_ns: u64,
        value: T,
    ) -> Result<u64, RuntimeError> {
        note_loan();
        let mut sample = self.publisher.loan_uninit().map_err(RuntimeError::send)?;
        let now = monotonic_ns();
        *sample.user_header_mut() = FrameHeader {
            seq,
            origin_time_ns,
            publish_time_ns: now,
        };
        self.send(sample.write_payload(value))?;
        Ok(now)
    }

    /// Publish as the origin of a frame: origin time = publish time = now.
    pub fn publish_origin(&mut self, seq: u64, value: T) -> Result<u64, RuntimeError> {
        note_loan();
        let mut sample = self.publisher.loan_uninit().map_err(RuntimeError::send)?;
        let now = monotonic_ns();
        *sample.user_header_mut() = FrameHeader {
            seq,
            origin_time_ns: now,
            publish_time_ns: now,
        };
        self.send(sample.write_payload(value))?;
        Ok(now)
    }

    fn send(
        &mut self,
        sample: iceoryx2::sample_mut::SampleMut<ipc::Service, T, FrameHeader>,
    ) -> Result<(), RuntimeError> {
        sample.send().map_err(RuntimeError::send)?;
        self.sent += 1;
        if let Some(n) = &self.notifier {
            match n.notify() {
                Ok(_) => {}
                // The first notify measures from the service's creation,
                // not from a previous frame: no lateness of ours.
                Err(NotifierNotifyError::MissedDeadline) if self.sent > 1 => {
                    self.late_notifies += 1
                }
                Err(NotifierNotifyError::MissedDeadline) => {}
                Err(_) => self.notify_errors += 1,
            }
        }
        Ok(())
    }

    /// Samples sent.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// `notify()` calls that reported `MissedDeadline` (we were late).
    pub fn late_notifies(&self) -> u64 {
        self.late_notifies
    }

    /// `notify()` calls that failed otherwise.
    pub fn notify_errors(&self) -> u64 {
        self.notify_errors
    }
}

/// How a wait on a subscriber's listener ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Woken {
    /// At least one notification arrived (there may be a new sample).
    Notified,
    /// The timeout passed.
    Timeout,
}

/// "Latest wins" subscriber of one frame topic, optionally with a listener.
#[derive(Debug)]
pub struct FrameSubscriber<T: Topic> {
    subscriber: Sub<T>,
    listener: Option<Listener<ipc::Service>>,
    last_seq: Option<u64>,
    received: u64,
    lost: u64,
    waits: core::cell::Cell<WaitStats>,
    stall_threshold_ns: u64,
}

/// How a process's waits went: stalls (a wait that ended much later than
/// asked: the process, the graph or the host was frozen) and waits that a
/// signal interrupted (and that were resumed).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WaitStats {
    /// Waits that ended more than the stall threshold after they were due.
    pub stalls: u64,
    /// The longest such overshoot, ns.
    pub longest_stall_ns: u64,
    /// Waits a signal interrupted.
    pub interrupted: u64,
}

impl WaitStats {
    /// Count a wake-up `late_ns` after it was due, against `threshold_ns`.
    pub fn observe_lateness(&mut self, late_ns: u64, threshold_ns: u64) {
        if late_ns > threshold_ns {
            self.stalls += 1;
            self.longest_stall_ns = self.longest_stall_ns.max(late_ns);
        }
    }
}

/// Stall threshold of a subscriber until set ([`FrameSubscriber::set_stall_threshold_ns`]), ns.
pub const DEFAULT_STALL_THRESHOLD_NS: u64 = 50_000_000;

impl<T: Topic> FrameSubscriber<T> {
    /// Stage subscriber on `T::SERVICE`: buffer 1 and a listener to wait on.
    pub fn create(graph: &Graph, deadline_ns: u64) -> Result<Self, RuntimeError> {
        Self::create_named(graph, T::SERVICE, 0, 1, Some(deadline_ns))
    }

    /// Subscriber on `suffix` (`history` as the service's, which must match
    /// its creator) keeping up to `buffer` samples; a listener is attached
    /// when `deadline_ns` is given (it must equal the producer's).
    pub fn create_named(
        graph: &Graph,
        suffix: &str,
        history: usize,
        buffer: usize,
        deadline_ns: Option<u64>,
    ) -> Result<Self, RuntimeError> {
        let service = open_pubsub::<T>(graph, suffix, history)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, MONITOR_BUFFER))
            .create()
            .map_err(|e| RuntimeError::setup(format!("create subscriber on {suffix}"), e))?;
        let listener = match deadline_ns {
            Some(d) => Some(
                open_event(graph, suffix, d)?
                    .listener_builder()
                    .create()
                    .map_err(|e| RuntimeError::setup(format!("create listener on {suffix}"), e))?,
            ),
            None => None,
        };
        Ok(FrameSubscriber {
            subscriber,
            listener,
            last_seq: None,
            received: 0,
            lost: 0,
            waits: core::cell::Cell::new(WaitStats::default()),
            stall_threshold_ns: DEFAULT_STALL_THRESHOLD_NS,
        })
    }

    /// Subscriber of a "newest only" topic ([`FramePublisher::create_latest_only`]).
    pub fn create_latest_only(graph: &Graph, suffix: &str) -> Result<Self, RuntimeError> {
        let service = open_pubsub_sized::<T>(graph, suffix, 1, 1)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|e| RuntimeError::setup(format!("create subscriber on {suffix}"), e))?;
        Ok(FrameSubscriber {
            subscriber,
            listener: None,
            last_seq: None,
            received: 0,
            lost: 0,
            waits: core::cell::Cell::new(WaitStats::default()),
            stall_threshold_ns: DEFAULT_STALL_THRESHOLD_NS,
        })
    }

    /// Wait for a notification for at most `timeout_ns` (`None`: until one
    /// arrives) and drain all pending notifications. Without a listener this
    /// returns [`Woken::Timeout`] at once. The kernel rounds socket timeouts
    /// up to its tick (4 ms at HZ=250): deadlines may be seen up to a tick
    /// late, never early.
    pub fn wait(&self, timeout_ns: Option<u64>) -> Result<Woken, RuntimeError> {
        let Some(listener) = &self.listener else {
            return Ok(Woken::Timeout);
        };
        let end = timeout_ns.map(|t| monotonic_ns().saturating_add(t));
        let mut stats = self.waits.get();
        let woken = loop {
            let result = match end.map(|e| e.saturating_sub(monotonic_ns())) {
                // SO_RCVTIMEO of zero means "forever": never pass a sub-µs wait.
                Some(t) if t < 1_000 => listener.try_wait(|_| {}),
                Some(t) => listener.timed_wait(|_| {}, Duration::from_nanos(t)),
                None => listener.blocking_wait(|_| {}),
            };
            match result {
                Ok(n) if n > 0 => break Woken::Notified,
                Ok(_) => break Woken::Timeout,
                // A signal (SIGCHLD, SIGWINCH, SIGSTOP/SIGCONT, the cgroup
                // freezer) interrupted the wait: wait again for what is left.
                Err(ListenerWaitError::InterruptSignal) => {
                    stats.interrupted += 1;
                    if end.is_some_and(|e| monotonic_ns() >= e) {
                        break Woken::Timeout;
                    }
                }
                Err(e) => return Err(RuntimeError::receive(e)),
            }
        };
        if let Some(e) = end {
            stats.observe_lateness(monotonic_ns().saturating_sub(e), self.stall_threshold_ns);
        }
        self.waits.set(stats);
        Ok(woken)
    }

    /// How the waits went so far.
    pub fn wait_stats(&self) -> WaitStats {
        self.waits.get()
    }

    /// Count a stall when a wait ends more than `ns` after its timeout.
    pub fn set_stall_threshold_ns(&mut self, ns: u64) {
        self.stall_threshold_ns = ns;
    }

    /// Drain every buffered sample and return the newest (`None` when there
    /// was none). Gaps in the sequence numbers are counted as lost frames.
    pub fn take_latest(&mut self) -> Result<Option<Frame<T>>, RuntimeError> {
        let mut latest = None;
        while let Some(sample) = self.subscriber.receive().map_err(RuntimeError::receive)? {
            let mut frame = Frame {
                header: *sample.user_header(),
                value: *sample.payload(),
                fresh: false,
            };
            frame.fresh = frame.header.origin_time_ns != 0 && self.account(frame.header.seq);
            latest = Some(match latest {
                // A fresh frame overwritten by a repeat in the same drain
                // still counts as fresh.
                Some(Frame { fresh: true, .. }) => Frame {
                    fresh: true,
                    ..frame
                },
                _ => frame,
            });
        }
        Ok(latest)
    }

    /// Drain every buffered sample, oldest first, into `each` (monitors).
    pub fn drain(&mut self, mut each: impl FnMut(Frame<T>)) -> Result<usize, RuntimeError> {
        let mut n = 0;
        while let Some(sample) = self.subscriber.receive().map_err(RuntimeError::receive)? {
            let mut frame = Frame {
                header: *sample.user_header(),
                value: *sample.payload(),
                fresh: false,
            };
            frame.fresh = frame.header.origin_time_ns != 0 && self.account(frame.header.seq);
            each(frame);
            n += 1;
        }
        Ok(n)
    }

    /// Count `seq`; true when it is a new frame. A smaller number than the
    /// last means the producer restarted: counted as new, no loss.
    fn account(&mut self, seq: u64) -> bool {
        match self.last_seq {
            Some(last) if seq == last => return false,
            Some(last) if seq > last => self.lost += seq - last - 1,
            _ => {}
        }
        self.last_seq = Some(seq);
        self.received += 1;
        true
    }

    /// Distinct new frames received.
    pub fn received(&self) -> u64 {
        self.received
    }

    /// Frames skipped in the sequence (overwritten before read, or never sent).
    pub fn lost(&self) -> u64 {
        self.lost
    }

    /// Sequence number of the newest frame seen.
    pub fn last_seq(&self) -> Option<u64> {
        self.last_seq
    }
}
