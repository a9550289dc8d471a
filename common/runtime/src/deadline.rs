//! Deadline monitoring of one link (pure logic, no shared memory).
//!
//! A frame is missed when nothing arrives within the period plus a grace
//! after the previous arrival (20 ms + 5 ms by default); while the link stays
//! silent a further miss is counted every period. Nothing is counted before
//! the first frame ever arrives (the link is not up yet). The stage waits on
//! its listener with a timeout computed by [`LinkDeadline::timeout_ns`], so
//! this replaces iceoryx2's `WaitSet::attach_deadline` (whose wake-ups
//! allocate) with the same semantics.

/// Deadline state of one upstream link.
#[derive(Debug, Clone)]
pub struct LinkDeadline {
    first_ns: u64,
    period_ns: u64,
    next_ns: Option<u64>,
    misses: u64,
    consecutive: u64,
}

impl LinkDeadline {
    /// A monitor that counts a miss `first_ns` after an arrival (period +
    /// grace) and then every `period_ns`.
    pub fn new(first_ns: u64, period_ns: u64) -> Self {
        LinkDeadline {
            first_ns: first_ns.max(1),
            period_ns: period_ns.max(1),
            next_ns: None,
            misses: 0,
            consecutive: 0,
        }
    }

    /// A frame arrived at `now_ns`.
    pub fn arrived(&mut self, now_ns: u64) {
        self.next_ns = Some(now_ns + self.first_ns);
        self.consecutive = 0;
    }

    /// Count the misses due by `now_ns`; returns how many were new (0 when the
    /// deadline has not passed). After a stall of several periods every
    /// elapsed period counts once.
    pub fn poll(&mut self, now_ns: u64) -> u64 {
        let Some(next) = self.next_ns else {
            return 0;
        };
        if now_ns < next {
            return 0;
        }
        let n = (now_ns - next) / self.period_ns + 1;
        self.next_ns = Some(next + n * self.period_ns);
        self.misses += n;
        self.consecutive += n;
        n
    }

    /// Time until the next deadline, ns (`None` while the link is not up:
    /// wait without a deadline, or with the caller's own tick).
    pub fn timeout_ns(&self, now_ns: u64) -> Option<u64> {
        self.next_ns.map(|n| n.saturating_sub(now_ns))
    }

    /// Total misses.
    pub fn misses(&self) -> u64 {
        self.misses
    }

    /// Misses since the last arrival.
    pub fn consecutive(&self) -> u64 {
        self.consecutive
    }

    /// True once a first frame has arrived.
    pub fn is_up(&self) -> bool {
        self.next_ns.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn nothing_counts_before_the_first_frame() {
        let mut d = LinkDeadline::new(25 * MS, 20 * MS);
        assert_eq!(d.poll(10_000 * MS), 0);
        assert_eq!(d.timeout_ns(0), None);
        assert!(!d.is_up());
    }

    #[test]
    fn on_time_frames_never_miss() {
        let mut d = LinkDeadline::new(25 * MS, 20 * MS);
        for k in 0..100 {
            let t = k * 20 * MS + (k % 3) * MS;
            assert_eq!(d.poll(t), 0);
            d.arrived(t);
        }
        assert_eq!(d.misses(), 0);
    }

    #[test]
    fn silence_misses_after_period_plus_grace_then_every_period() {
        let mut d = LinkDeadline::new(25 * MS, 20 * MS);
        d.arrived(0);
        assert_eq!(d.timeout_ns(0), Some(25 * MS));
        assert_eq!(d.poll(25 * MS - 1), 0);
        assert_eq!(d.poll(25 * MS), 1);
        assert_eq!(d.timeout_ns(25 * MS), Some(20 * MS));
        assert_eq!(d.poll(44 * MS), 0);
        assert_eq!(d.poll(45 * MS), 1);
        // A 100 ms stall of the monitor itself counts every elapsed period.
        assert_eq!(d.poll(145 * MS), 5);
        assert_eq!(d.misses(), 7);
        assert_eq!(d.consecutive(), 7);
        d.arrived(150 * MS);
        assert_eq!(d.consecutive(), 0);
        assert_eq!(d.misses(), 7);
    }
}
