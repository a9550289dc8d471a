//! The input reader's loop: the graph's clock.
//!
//! Frame `k` is due at `start + k·20 ms` (`clock_nanosleep` with
//! `TIMER_ABSTIME`); it samples the scenario at ride time `k·20 ms`, so the
//! ride stays on wall-clock time even when frames are skipped. A wake-up
//! later than `graph.overrun_threshold_ms` is an overrun; frames whose time
//! passed entirely are skipped (counted in `frames_lost`), never sent in a
//! burst. Every sample's origin time is its publish time.
//!
//! At the end of the ride (`--at-end`): `hold` (default) keeps publishing
//! the last input and reports the `finished` state (the launcher then parks
//! and stops the graph); `loop` starts the ride again.

use clap::{Parser, ValueEnum};
use hexacue_common::constants::{FRAME_PERIOD_NS, FRAME_PERIOD_S};
use hexacue_common::wire::{DriverInput, ProcessState, StageKind};
use hexacue_input::{Scenario, ScenarioFrame, ScenarioKind};
use hexacue_runtime::ports::FramePublisher;
use hexacue_runtime::process::{start, ProcessArgs, UsageError};
use hexacue_runtime::time::{monotonic_ns, FrameClock};

/// hexacue input reader: plays a scenario as driver input, one frame every
/// 20 ms on an absolute clock.
#[derive(Debug, Parser)]
#[command(name = "hexacue-input", version)]
struct Args {
    /// Scenario: builtin:figure6 | builtin:random:SEED | a driver-input CSV
    /// file (vehicle-motion scenarios bypass the dynamics and run in
    /// `hexacue sim`).
    #[arg(long, default_value = "builtin:figure6", value_name = "SPEC")]
    scenario: String,
    /// What to do when the ride ends.
    #[arg(long, value_enum, default_value_t = AtEnd::Hold)]
    at_end: AtEnd,
    /// Stop after this many frames (0 = run until stopped).
    #[arg(long, default_value_t = 0, value_name = "N")]
    frames: u64,
    #[command(flatten)]
    common: ProcessArgs,
}

/// End-of-ride behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum AtEnd {
    /// Keep publishing the last input; report `finished`.
    Hold,
    /// Start the ride again.
    Loop,
}

pub fn run() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut p = start(&args.common, StageKind::Input)?;
    let scenario = Scenario::parse(&args.scenario, &p.cfg)?;
    if scenario.kind() != ScenarioKind::Driver {
        return Err(UsageError(format!(
            "scenario `{}` gives vehicle motion, not driver input: the graph's input reader feeds \
             the bicycle dynamics, so use builtin:figure6, builtin:random:SEED or a driver-input CSV (vehicle-motion \
             scenarios run in `hexacue sim`)",
            args.scenario
        ))
        .into());
    }
    let duration_s = scenario.duration_s();
    let overrun_ns = (p.cfg.graph.overrun_threshold_ms * 1e6) as u64;
    let mut publ = FramePublisher::<DriverInput>::create(&p.graph, p.cfg.graph.deadline_ns())?;
    p.ready()?;
    tracing::info!(scenario = %scenario.name(), duration_s, "input reader started");
    let mut clock = FrameClock::new(monotonic_ns() + FRAME_PERIOD_NS, FRAME_PERIOD_NS);
    let mut last = DriverInput::default();
    while p.stop.requested().is_none() {
        let tick = match clock.wait() {
            Ok(t) => t,
            Err(nix::errno::Errno::EINTR) => continue,
            Err(e) => return Err(anyhow::anyhow!("clock_nanosleep failed: {e}")),
        };
        let ride_s = tick.frame as f64 * FRAME_PERIOD_S;
        let (t_s, finished) = match args.at_end {
            AtEnd::Loop => (ride_s % duration_s.max(FRAME_PERIOD_S), false),
            AtEnd::Hold => (ride_s.min(duration_s), ride_s >= duration_s),
        };
        if let ScenarioFrame::Driver(d) = scenario.sample(t_s) {
            last = d;
        }
        let published = publ.publish_origin(tick.frame, last)?;
        let s = p.status.status_mut();
        s.frames_out += 1;
        s.frames_lost += tick.skipped;
        if tick.late_ns > overrun_ns {
            s.overruns += 1;
        }
        s.late_notifies = publ.late_notifies();
        s.last_latency_ns = published.saturating_sub(tick.scheduled_ns);
        s.max_latency_ns = s.max_latency_ns.max(s.last_latency_ns);
        p.status.set_state(if finished {
            ProcessState::Finished
        } else {
            ProcessState::Running
        });
        p.status.frame_done()?;
        if args.frames > 0 && tick.frame + 1 >= args.frames {
            break;
        }
    }
    p.stopping();
    Ok(())
}
