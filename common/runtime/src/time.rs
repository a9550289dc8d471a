//! CLOCK_MONOTONIC time and the absolute 20 ms frame clock.
//!
//! Every timestamp in the graph ([`FrameHeader`](hexacue_common::wire::FrameHeader)
//! origin and publish times) is CLOCK_MONOTONIC in nanoseconds, so stages in
//! different processes compare them directly. The frame clock sleeps with
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` on an absolute schedule:
//! a late wake-up does not shift the following frames (a relative sleep such
//! as `Node::wait` drifts), and frames whose time has passed entirely are
//! skipped and counted rather than published in a burst.

use std::time::Duration;

use nix::errno::Errno;
use nix::sys::time::TimeSpec;
use nix::time::{clock_gettime, clock_nanosleep, ClockId, ClockNanosleepFlags};

/// CLOCK_MONOTONIC now, ns.
pub fn monotonic_ns() -> u64 {
    // CLOCK_MONOTONIC always exists on Linux; a failure would be a kernel bug,
    // and 0 is a harmless value for a timestamp.
    match clock_gettime(ClockId::CLOCK_MONOTONIC) {
        Ok(ts) => ts.tv_sec() as u64 * 1_000_000_000 + ts.tv_nsec() as u64,
        Err(_) => 0,
    }
}

/// Sleep until CLOCK_MONOTONIC reaches `deadline_ns` (absolute). Returns early
/// only on a signal (`Err(EINTR)`); the caller re-checks its stop flag.
pub fn sleep_until_ns(deadline_ns: u64) -> Result<(), Errno> {
    let ts = TimeSpec::new(
        (deadline_ns / 1_000_000_000) as _,
        (deadline_ns % 1_000_000_000) as _,
    );
    clock_nanosleep(
        ClockId::CLOCK_MONOTONIC,
        ClockNanosleepFlags::TIMER_ABSTIME,
        &ts,
    )
    .map(|_| ())
}

/// What one wake-up of the [`FrameClock`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Frame index on the absolute schedule (0, 1, 2, …; skipped frames
    /// advance it too).
    pub frame: u64,
    /// The frame's scheduled time, ns.
    pub scheduled_ns: u64,
    /// When the clock actually woke, ns.
    pub now_ns: u64,
    /// How late the wake-up was, ns.
    pub late_ns: u64,
    /// Whole frames whose time had already passed and were skipped.
    pub skipped: u64,
}

/// An absolute periodic schedule: frame `k` is due at `start + k·period`.
#[derive(Debug, Clone)]
pub struct FrameClock {
    start_ns: u64,
    period_ns: u64,
    next_frame: u64,
}

impl FrameClock {
    /// A clock whose frame 0 is due at `start_ns`.
    pub fn new(start_ns: u64, period_ns: u64) -> Self {
        FrameClock {
            start_ns,
            period_ns: period_ns.max(1),
            next_frame: 0,
        }
    }

    /// The period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// When the next frame is due, ns.
    pub fn next_due_ns(&self) -> u64 {
        self.start_ns + self.next_frame * self.period_ns
    }

    /// Account for a wake-up at `now_ns` (pure logic, used by [`Self::wait`]):
    /// the due frame is taken; frames whose own time has also passed by a
    /// whole period are skipped, so the schedule never bursts to catch up.
    pub fn advance(&mut self, now_ns: u64) -> Tick {
        let due = self.next_due_ns();
        let late = now_ns.saturating_sub(due);
        let skipped = late / self.period_ns;
        let frame = self.next_frame + skipped;
        self.next_frame = frame + 1;
        let scheduled_ns = self.start_ns + frame * self.period_ns;
        Tick {
            frame,
            scheduled_ns,
            now_ns,
            late_ns: now_ns.saturating_sub(scheduled_ns),
            skipped,
        }
    }

    /// Sleep until the next frame is due and take it. `Err(EINTR)` when a
    /// signal interrupted the sleep (no frame is taken then).
    pub fn wait(&mut self) -> Result<Tick, Errno> {
        sleep_until_ns(self.next_due_ns())?;
        Ok(self.advance(monotonic_ns()))
    }
}

/// `ns` as a [`Duration`].
pub fn ns_to_duration(ns: u64) -> Duration {
    Duration::from_nanos(ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: u64 = 20_000_000;

    #[test]
    fn on_time_ticks_follow_the_absolute_schedule() {
        let mut c = FrameClock::new(1_000, P);
        for k in 0..10u64 {
            let t = c.advance(1_000 + k * P + 50_000);
            assert_eq!(t.frame, k);
            assert_eq!(t.skipped, 0);
            assert_eq!(t.late_ns, 50_000);
            assert_eq!(t.scheduled_ns, 1_000 + k * P);
        }
        assert_eq!(c.next_due_ns(), 1_000 + 10 * P);
    }

    #[test]
    fn a_late_wake_up_does_not_shift_later_frames() {
        let mut c = FrameClock::new(0, P);
        c.advance(0);
        // 15 ms late: same frame, no skip, the next is still due at 2·P.
        let t = c.advance(P + 15_000_000);
        assert_eq!((t.frame, t.skipped), (1, 0));
        assert_eq!(c.next_due_ns(), 2 * P);
    }

    #[test]
    fn a_stall_skips_whole_frames_instead_of_bursting() {
        let mut c = FrameClock::new(0, P);
        c.advance(0);
        // Woken 65 ms after frame 1 was due: frames 1..3 passed, take 4.
        let t = c.advance(P + 65_000_000);
        assert_eq!(t.skipped, 3);
        assert_eq!(t.frame, 4);
        assert_eq!(t.late_ns, 5_000_000);
        assert_eq!(c.next_due_ns(), 5 * P);
    }

    #[test]
    fn sleep_until_the_past_returns_at_once() {
        let now = monotonic_ns();
        assert!(now > 0);
        sleep_until_ns(now.saturating_sub(1_000_000)).expect("no signal");
        assert!(monotonic_ns() >= now);
    }
}
