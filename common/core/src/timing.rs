//! Per-frame timing of a process, kept without allocation: a fixed-size
//! log-linear histogram ([`Histogram`], 32 bins per octave, so a percentile
//! read from it is within 1/32 ≈ 3 % of the true value; exact below 64 ns)
//! and the [`StageTiming`] sample every process of the graph (and every
//! process of the bare baseline chain of `hexacue bench jitter`) publishes
//! on `<prefix>/timing/<name>`: frame-interval error, wake-up latency after
//! the upstream notification (the input reader: after its timer) and
//! compute time per frame.

use iceoryx2::prelude::ZeroCopySend;

use crate::wire::Topic;

/// Sub-buckets per octave.
const SUB: u64 = 32;
/// Bins of a [`Histogram`]: exact below 64 ns, then 32 per octave up to
/// 2³⁶ ns (68.7 s); larger values land in the last bin.
pub const HISTOGRAM_BINS: usize = 1024;

/// A log-linear histogram of durations in ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::Histogram.v1")]
#[repr(C)]
pub struct Histogram {
    /// Values recorded.
    pub count: u64,
    /// Largest value, ns (exact).
    pub max_ns: u64,
    /// Sum of the values, ns (for a mean).
    pub sum_ns: u64,
    /// Counts per bin ([`Histogram::bin_of`]).
    pub bins: [u32; HISTOGRAM_BINS],
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            count: 0,
            max_ns: 0,
            sum_ns: 0,
            bins: [0; HISTOGRAM_BINS],
        }
    }
}

impl Histogram {
    /// The bin of `ns`.
    pub fn bin_of(ns: u64) -> usize {
        if ns < 2 * SUB {
            return ns as usize;
        }
        let e = 63 - u64::from(ns.leading_zeros()); // ≥ 6
        let shift = e - 5;
        let idx = 2 * SUB + (e - 6) * SUB + ((ns >> shift) - SUB);
        (idx as usize).min(HISTOGRAM_BINS - 1)
    }

    /// The smallest value of bin `i`, ns.
    pub fn bin_low(i: usize) -> u64 {
        let i = i as u64;
        if i < 2 * SUB {
            return i;
        }
        let e = (i - 2 * SUB) / SUB + 6;
        let m = (i - 2 * SUB) % SUB + SUB;
        m << (e - 5)
    }

    /// Record one value.
    pub fn record(&mut self, ns: u64) {
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns = self.sum_ns.saturating_add(ns);
        let b = &mut self.bins[Self::bin_of(ns)];
        *b = b.saturating_add(1);
    }

    /// Add every value of `other`.
    pub fn merge(&mut self, other: &Histogram) {
        self.count += other.count;
        self.max_ns = self.max_ns.max(other.max_ns);
        self.sum_ns = self.sum_ns.saturating_add(other.sum_ns);
        for (a, b) in self.bins.iter_mut().zip(&other.bins) {
            *a = a.saturating_add(*b);
        }
    }

    /// The `q`-quantile (0 < q ≤ 1) by nearest rank: the middle of the bin
    /// that holds the value of rank ⌈q·count⌉, never above the maximum;
    /// 0 when empty.
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += u64::from(n);
            if seen >= rank {
                let lo = Self::bin_low(i);
                let hi = if i + 1 < HISTOGRAM_BINS {
                    Self::bin_low(i + 1)
                } else {
                    lo
                };
                return (lo + hi.saturating_sub(lo) / 2).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// Mean, ns (0 when empty).
    pub fn mean_ns(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum_ns as f64 / self.count as f64
        }
    }
}

/// The timing of one process's frames so far, published on
/// `<prefix>/timing/<name>` at its status cadence (history 1, polled).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::StageTiming.v1")]
#[repr(C)]
pub struct StageTiming {
    /// Frames timed.
    pub frames: u64,
    /// |interval − period| between consecutive frames' publish times (the
    /// input reader: |wake-up − scheduled time|, the clock's own error).
    pub interval_error: Histogram,
    /// From the upstream's publish time (stamped just before its `send` and
    /// `notify`) to this process waking with the frame; the input reader:
    /// from the scheduled time to waking.
    pub wake: Histogram,
    /// From waking to this process's own publish time.
    pub compute: Histogram,
}

impl Topic for StageTiming {
    /// Prefix of the timing topics; each process publishes on
    /// [`timing_service`]`(name)`.
    const SERVICE: &'static str = "timing";
}

/// Service-name suffix of a process's timing topic: `timing/<name>`.
pub fn timing_service(process_name: &str) -> String {
    format!("timing/{process_name}")
}

/// Frame period the interval error is measured against, ns.
const PERIOD_NS: u64 = crate::constants::FRAME_PERIOD_NS;

/// Builds a [`StageTiming`] frame by frame (no allocation).
#[derive(Debug, Clone, Default)]
pub struct TimingRecorder {
    timing: StageTiming,
    last: Option<(u64, u64)>,
}

impl TimingRecorder {
    /// A frame `seq` that woke `wake_ns` after its cause and was published
    /// at `published_ns` after computing for `compute_ns`; the interval
    /// error is taken between consecutive sequence numbers only.
    pub fn frame(&mut self, seq: u64, wake_ns: u64, compute_ns: u64, published_ns: u64) {
        let t = &mut self.timing;
        t.frames += 1;
        t.wake.record(wake_ns);
        t.compute.record(compute_ns);
        if let Some((s, p)) = self.last {
            if seq == s + 1 {
                let dt = published_ns.saturating_sub(p);
                t.interval_error.record(dt.abs_diff(PERIOD_NS));
            }
        }
        self.last = Some((seq, published_ns));
    }

    /// A clock tick `late_ns` after it was due, published `compute_ns`
    /// after waking (the input reader: its interval error is its lateness).
    pub fn tick(&mut self, late_ns: u64, compute_ns: u64) {
        let t = &mut self.timing;
        t.frames += 1;
        t.wake.record(late_ns);
        t.interval_error.record(late_ns);
        t.compute.record(compute_ns);
    }

    /// The timing so far.
    pub fn timing(&self) -> &StageTiming {
        &self.timing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_are_monotonic_and_within_three_percent() {
        let mut last = 0;
        for ns in (0..200_000u64).chain((1..2000).map(|k| k * 1_000_003)) {
            let b = Histogram::bin_of(ns);
            assert!(b >= last, "{ns}");
            last = b;
            let lo = Histogram::bin_low(b);
            assert!(lo <= ns, "{ns}: low {lo}");
            assert!((ns - lo) as f64 <= ns as f64 / 32.0 + 1.0, "{ns}: low {lo}");
        }
        assert_eq!(Histogram::bin_of(u64::MAX), HISTOGRAM_BINS - 1);
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let mut h = Histogram::default();
        for us in 1..=1000u64 {
            h.record(us * 1000);
        }
        let p50 = h.quantile_ns(0.5) as f64;
        assert!((p50 - 500_000.0).abs() < 500_000.0 / 30.0, "{p50}");
        let p99 = h.quantile_ns(0.99) as f64;
        assert!((p99 - 990_000.0).abs() < 990_000.0 / 30.0, "{p99}");
        assert_eq!(h.quantile_ns(1.0), 1_000_000);
        assert_eq!(h.count, 1000);
        assert_eq!(Histogram::default().quantile_ns(0.5), 0);
    }

    #[test]
    fn interval_error_only_between_consecutive_frames() {
        let mut r = TimingRecorder::default();
        r.frame(1, 10, 5, 1_000_000);
        r.frame(2, 10, 5, 21_000_500);
        r.frame(4, 10, 5, 61_000_000);
        let t = r.timing();
        assert_eq!(t.frames, 3);
        assert_eq!(t.interval_error.count, 1);
        assert_eq!(t.interval_error.max_ns, 500);
    }
}
