//! A [`Scenario`] played in real time as a [`Source`].
//!
//! Ride time is `now − start`, where start is the first poll's time, so the
//! ride stays on wall-clock time when frames are skipped. At the end the
//! source holds the last frame ([`SourceFlags::ENDED`]) or starts again.

use hexacue_common::constants::{FRAME_PERIOD_NS, FRAME_PERIOD_S};

use crate::scenario::{Scenario, ScenarioFrame, ScenarioKind};

use super::{OutputKind, Source, SourceCounters, SourceFlags, SourceFrame, SourceOutput};

/// What happens at the end of the ride (also `hexacue node input --at-end`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AtEnd {
    /// Keep giving the last frame, flagged [`SourceFlags::ENDED`] (the
    /// input process then reports `finished`).
    Hold,
    /// Start again.
    Loop,
}

/// A scenario as a source.
#[derive(Debug, Clone)]
pub struct ScenarioSource {
    scenario: Scenario,
    at_end: AtEnd,
    start_ns: Option<u64>,
    counters: SourceCounters,
}

impl ScenarioSource {
    /// Play `scenario`; ride time 0 is the first poll.
    pub fn new(scenario: Scenario, at_end: AtEnd) -> Self {
        ScenarioSource {
            scenario,
            at_end,
            start_ns: None,
            counters: SourceCounters::default(),
        }
    }

    /// The scenario played.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

impl Source for ScenarioSource {
    fn output_kind(&self) -> OutputKind {
        match self.scenario.kind() {
            ScenarioKind::Driver => OutputKind::Driver,
            ScenarioKind::Motion => OutputKind::Motion,
        }
    }

    fn poll(&mut self, now_ns: u64) -> SourceFrame {
        let start = *self.start_ns.get_or_insert(now_ns);
        // Whole frames times the period, plus the rest: on the 20 ms grid
        // this is exactly `k · 0.02`, the time the offline chain samples.
        let dt = now_ns.saturating_sub(start);
        let ride_s =
            (dt / FRAME_PERIOD_NS) as f64 * FRAME_PERIOD_S + (dt % FRAME_PERIOD_NS) as f64 * 1e-9;
        let d = self.scenario.duration_s();
        let (t_s, ended) = match self.at_end {
            AtEnd::Loop if d > 0.0 => (ride_s % d, false),
            AtEnd::Loop => (0.0, false),
            AtEnd::Hold => (ride_s.min(d), ride_s >= d),
        };
        self.counters.accepted += 1;
        let output = match self.scenario.sample(t_s) {
            ScenarioFrame::Driver(x) => SourceOutput::Driver(x),
            ScenarioFrame::Motion(m) => SourceOutput::Motion(m),
        };
        SourceFrame {
            output,
            flags: SourceFlags(if ended { SourceFlags::ENDED } else { 0 }),
            counters: self.counters,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexacue_common::config::Config;

    #[test]
    fn plays_on_wall_clock_and_holds_at_end() {
        let s = Scenario::from_csv_str(
            "t_s,steer_rad,pedal_torque_nm,brake\n0,0,0,0\n1,0.1,10,0\n",
            "mem",
            &Default::default(),
        )
        .expect("csv");
        let mut src = ScenarioSource::new(s, AtEnd::Hold);
        assert_eq!(src.output_kind(), OutputKind::Driver);
        let t0 = 5_000_000_000;
        src.poll(t0);
        let f = src.poll(t0 + 500_000_000);
        let SourceOutput::Driver(d) = f.output else {
            panic!("driver")
        };
        assert!((d.pedal_torque_nm - 5.0).abs() < 1e-9);
        assert!(!f.flags.has(SourceFlags::ENDED));
        let f = src.poll(t0 + 3_000_000_000);
        assert!(f.flags.has(SourceFlags::ENDED));
    }

    #[test]
    fn builtin_motion_scenario_loops() {
        let s = Scenario::parse("builtin:sine", &Config::default()).expect("sine");
        let d = s.duration_s();
        let mut src = ScenarioSource::new(s, AtEnd::Loop);
        assert_eq!(src.output_kind(), OutputKind::Motion);
        let a = src.poll(0);
        let b = src.poll((d * 1e9) as u64);
        assert_eq!(a.output, b.output);
        assert!(!b.flags.has(SourceFlags::ENDED));
    }
}
