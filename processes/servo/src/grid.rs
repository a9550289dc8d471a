//! The input's frame grid, as the servo process sees it.
//!
//! The input reader publishes frame `k` at `start + k·20 ms` plus its
//! clock's lateness (≥ 0: an absolute `clock_nanosleep` never wakes early),
//! and every leg command carries that publish time as its origin. So the
//! next command cannot exist before the next instant of the grid, however
//! late the last one was. [`FrameGrid`] estimates the grid from the origins:
//! never later than the last origin (an origin is never earlier than its
//! grid instant), and on a steady grid within the smallest lateness of the
//! last [`WINDOW`] frames of it (tested over random lateness up to 18 ms and
//! skipped slots). That lets the servo's catch-up run the physics up to just
//! short of the next grid instant, where a guess from the last origin would
//! have to stay short of it by the worst lateness.

use hexacue_common::constants::FRAME_PERIOD_NS;

/// Frames over which the smallest lateness is gathered before the estimate
/// moves later by it (a grid that moved later, e.g. after a restart of the
/// input, is followed within two windows: 0.64 s).
pub const WINDOW: u32 = 16;

/// How much earlier than the estimated grid instant an origin may come and
/// still be taken for that instant, ns (the estimate's error, a few µs, is
/// far below it).
pub const SLACK_NS: u64 = 2_000_000;

/// Estimate of the input's frame grid from the origin times of its frames.
#[derive(Debug, Clone, Copy)]
pub struct FrameGrid {
    /// Estimated grid instant of the last origin seen, ns (0: none yet).
    last_ns: u64,
    /// The last origin seen, ns.
    last_origin_ns: u64,
    /// Smallest `origin − estimate` of this window, ns.
    min_excess_ns: u64,
    /// Origins seen in this window.
    seen: u32,
}

impl Default for FrameGrid {
    fn default() -> Self {
        FrameGrid::new()
    }
}

impl FrameGrid {
    /// An estimate with no origin seen yet.
    pub const fn new() -> Self {
        FrameGrid {
            last_ns: 0,
            last_origin_ns: 0,
            min_excess_ns: u64::MAX,
            seen: 0,
        }
    }

    /// Take the origin time of a fresh frame, ns, CLOCK_MONOTONIC (0, no
    /// origin, is ignored).
    pub fn observe(&mut self, origin_ns: u64) {
        if origin_ns == 0 || origin_ns == self.last_origin_ns {
            // No frame, or the last one again (a supervisor's hold).
            return;
        }
        if self.last_ns == 0 || origin_ns < self.last_origin_ns {
            // The first origin, or one from a grid that started again
            // earlier: the grid is at least this early.
            *self = FrameGrid {
                last_ns: origin_ns,
                last_origin_ns: origin_ns,
                ..FrameGrid::new()
            };
            return;
        }
        self.last_origin_ns = origin_ns;
        // The grid instant at or before the origin: slots skipped and a
        // stall of up to a period less [`SLACK_NS`] still fall on their own
        // instant, and so does a frame less late than the estimate's error
        // (up to the slack). A longer stall is taken for the next instant,
        // for that one frame.
        let periods = ((origin_ns - self.last_ns + SLACK_NS) / FRAME_PERIOD_NS).max(1);
        let instant = self.last_ns + periods * FRAME_PERIOD_NS;
        if origin_ns <= instant {
            // Earlier than the estimate: the grid is at least this early.
            self.last_ns = origin_ns;
            self.min_excess_ns = 0;
        } else {
            self.last_ns = instant;
            self.min_excess_ns = self.min_excess_ns.min(origin_ns - instant);
        }
        self.seen += 1;
        if self.seen == WINDOW {
            // Every frame of the window came at least this late: the grid
            // is that much later than estimated.
            self.last_ns += self.min_excess_ns;
            self.min_excess_ns = u64::MAX;
            self.seen = 0;
        }
    }

    /// The estimated grid instant of the last origin seen, ns (`None`
    /// before the first origin).
    pub fn last_instant_ns(&self) -> Option<u64> {
        (self.last_ns != 0).then_some(self.last_ns)
    }

    /// The earliest instant the frame after the last one seen can have as
    /// its origin, ns (`None` before the first origin).
    pub fn next_ns(&self) -> Option<u64> {
        (self.last_ns != 0).then(|| self.last_ns + FRAME_PERIOD_NS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const P: u64 = FRAME_PERIOD_NS;
    const START: u64 = 1_000_000_000_000;

    proptest! {
        /// On a steady grid, whatever the lateness (up to a period less the
        /// slack: a stall) and with slots skipped, the next instant predicted
        /// is never later than the true one by more than the smallest
        /// lateness of the last [`WINDOW`] frames; and, once one frame came
        /// within the slack (the first, here), never earlier than it (which
        /// would cost time, not correctness: the catch-up stops short).
        #[test]
        fn the_next_instant_is_within_the_smallest_recent_lateness(
            phase in 0u64..P,
            frames in prop::collection::vec(
                (0u64..(P - SLACK_NS), 0u64..100, prop::bool::weighted(0.02)),
                40..400,
            ),
        ) {
            let mut g = FrameGrid::new();
            let mut k = 0u64;
            let mut lateness = Vec::new();
            for (late_big, late_small, skip) in frames {
                if skip {
                    k += 1;
                }
                // Mostly tens of µs, now and then up to 18 ms.
                let late = if late_small < 3 && !lateness.is_empty() {
                    late_big
                } else {
                    late_small * 1_000
                };
                let nominal = START + phase + k * P;
                g.observe(nominal + late);
                lateness.push(late);
                let recent = &lateness[lateness.len().saturating_sub(WINDOW as usize)..];
                let bound = recent.iter().copied().min().unwrap();
                let next_true = nominal + P;
                let next = g.next_ns().unwrap();
                prop_assert!(next_true <= next && next <= next_true + bound,
                    "next {} true {} bound {}", next, next_true, bound);
                k += 1;
            }
        }
    }

    proptest! {
        /// Whatever the lateness of every frame, the first included, the
        /// next instant predicted is never later than the last origin plus
        /// one period: never worse than a guess from the last origin alone.
        #[test]
        fn the_next_instant_is_never_later_than_the_last_origins_guess(
            phase in 0u64..P,
            frames in prop::collection::vec(
                (0u64..(P - SLACK_NS), prop::bool::weighted(0.05)),
                1..200,
            ),
        ) {
            let mut g = FrameGrid::new();
            let mut k = 0u64;
            for (late, skip) in frames {
                k += u64::from(skip);
                let origin = START + phase + k * P + late;
                g.observe(origin);
                prop_assert!(g.next_ns().unwrap() <= origin + P);
                k += 1;
            }
        }
    }

    /// A grid estimate after `n` frames exactly on the instants from START.
    fn on_time(n: u64) -> FrameGrid {
        let mut g = FrameGrid::new();
        for k in 0..n {
            g.observe(START + k * P);
        }
        g
    }

    #[test]
    fn steady_lateness_is_learned_within_a_window() {
        let mut g = FrameGrid::new();
        let late = 7_000;
        for k in 0..(2 * u64::from(WINDOW)) {
            g.observe(START + k * P + late + (k % 5) * 3_000);
            // Never later than the frame's own origin grid instant plus its
            // smallest lateness.
            assert!(g.next_ns().unwrap() <= START + (k + 1) * P + late);
        }
        let next = g.next_ns().unwrap();
        let true_next = START + 2 * u64::from(WINDOW) * P;
        assert!(
            true_next <= next && next <= true_next + late,
            "{next} vs {true_next}"
        );
    }

    #[test]
    fn one_late_frame_does_not_move_the_estimate() {
        let mut g = on_time(5);
        // A 15 ms stall on frame 5, then on time again.
        g.observe(START + 5 * P + 15_000_000);
        assert_eq!(g.next_ns(), Some(START + 6 * P));
        g.observe(START + 6 * P + 5_000);
        assert_eq!(g.next_ns(), Some(START + 7 * P));
    }

    #[test]
    fn a_stall_of_almost_a_period_costs_one_frame() {
        let mut g = on_time(5);
        // 19 ms late: taken for the next instant, once.
        g.observe(START + 5 * P + 19_000_000);
        assert_eq!(g.next_ns(), Some(START + 6 * P + 19_000_000));
        g.observe(START + 6 * P + 4_000);
        assert_eq!(g.next_ns(), Some(START + 7 * P + 4_000));
    }

    #[test]
    fn skipped_slots_keep_their_instants() {
        let mut g = FrameGrid::new();
        g.observe(START);
        g.observe(START + 3 * P + 40_000);
        assert_eq!(g.next_ns(), Some(START + 4 * P));
    }

    #[test]
    fn a_grid_that_moves_is_followed() {
        let mut g = on_time(20);
        // Later by 7 ms (a restarted input): followed within two windows.
        let shift = 7_000_000;
        let base = START + 20 * P + shift;
        for k in 0..(2 * u64::from(WINDOW)) {
            g.observe(base + k * P + 2_000);
        }
        let true_next = base + 2 * u64::from(WINDOW) * P;
        let next = g.next_ns().unwrap();
        assert!(
            true_next <= next && next <= true_next + 2_000,
            "{next} vs {true_next}"
        );
        // Earlier by 9 ms: followed at once.
        let base = true_next - 9_000_000;
        g.observe(base);
        assert_eq!(g.next_ns(), Some(base + P));
    }

    #[test]
    fn a_repeated_origin_changes_nothing() {
        let mut g = FrameGrid::new();
        g.observe(START + 3_000);
        g.observe(START + P + 400_000);
        assert_eq!(g.next_ns(), Some(START + 2 * P + 3_000));
        g.observe(START + P + 400_000);
        assert_eq!(g.next_ns(), Some(START + 2 * P + 3_000));
    }

    #[test]
    fn no_origin_no_estimate() {
        let mut g = FrameGrid::default();
        assert_eq!(g.next_ns(), None);
        g.observe(0);
        assert_eq!(g.next_ns(), None);
    }
}
