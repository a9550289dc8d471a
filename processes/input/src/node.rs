//! The input process (`hexacue node input`): the graph's clock.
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

use clap::ValueEnum;
use hexacue_common::config::Config;
use hexacue_common::constants::{FRAME_PERIOD_NS, FRAME_PERIOD_S};
use hexacue_common::wire::{DriverInput, ProcessState, StageKind, Topic};
use hexacue_common::UsageError;
use hexacue_runtime::ports::{FramePublisher, WaitStats};
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::time::{monotonic_ns, FrameClock};
use hexacue_runtime::RuntimeError;

use crate::{Scenario, ScenarioFrame, ScenarioKind};

/// Options of `hexacue node input`.
#[derive(Debug, Clone, clap::Args)]
pub struct NodeArgs {
    /// Scenario: builtin:figure6 | builtin:random:SEED | a driver-input CSV
    /// file (vehicle-motion scenarios bypass the dynamics and run in
    /// `hexacue sim`).
    #[arg(long, default_value = "builtin:figure6", value_name = "SPEC")]
    pub scenario: String,
    /// What to do when the ride ends.
    #[arg(long, value_enum, default_value_t = AtEnd::Hold)]
    pub at_end: AtEnd,
    /// Stop after this many frames (0 = run until stopped).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub frames: u64,
    /// Options every process takes.
    #[command(flatten)]
    pub process: ProcessArgs,
}

/// End-of-ride behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AtEnd {
    /// Keep publishing the last input; report `finished`.
    Hold,
    /// Start the ride again.
    Loop,
}

/// The scenario of `spec`, refused unless it gives driver input (what the
/// graph's input process feeds the dynamics).
pub fn driver_scenario(spec: &str, cfg: &Config) -> anyhow::Result<Scenario> {
    let scenario = Scenario::parse(spec, cfg)?;
    if scenario.kind() != ScenarioKind::Driver {
        return Err(UsageError(format!(
            "scenario `{spec}` gives vehicle motion, not driver input: the graph's input process \
             feeds the bicycle dynamics, so use builtin:figure6, builtin:random:SEED or a driver-input CSV \
             (vehicle-motion scenarios run in `hexacue sim`)"
        ))
        .into());
    }
    Ok(scenario)
}

/// The input process: the scenario, the clock and the publisher.
#[derive(Debug)]
pub struct InputNode {
    started: Started,
    publ: FramePublisher<DriverInput>,
    clock: FrameClock,
    scenario: Scenario,
    at_end: AtEnd,
    duration_s: f64,
    overrun_ns: u64,
    last: DriverInput,
    frames: u64,
    done: bool,
    waits: WaitStats,
    stall_ns: u64,
}

impl InputNode {
    /// Check the scenario, join the graph and open the port (the process is
    /// then `ready`); the first frame is due one period later.
    pub fn new(cfg: Config, args: &NodeArgs) -> anyhow::Result<Self> {
        let scenario = driver_scenario(&args.scenario, &cfg)?;
        let mut started = start(cfg, &args.process, StageKind::Input)?;
        let publ =
            FramePublisher::<DriverInput>::create(&started.graph, started.cfg.graph.deadline_ns())?;
        started.ready()?;
        tracing::info!(scenario = %scenario.name(), duration_s = scenario.duration_s(), "input started");
        let started_stall_ns = started.cfg.graph.stall_threshold_ns();
        Ok(InputNode {
            overrun_ns: (started.cfg.graph.overrun_threshold_ms * 1e6) as u64,
            duration_s: scenario.duration_s(),
            started,
            publ,
            clock: FrameClock::new(monotonic_ns() + FRAME_PERIOD_NS, FRAME_PERIOD_NS),
            scenario,
            at_end: args.at_end,
            last: DriverInput::default(),
            frames: args.frames,
            done: false,
            waits: WaitStats::default(),
            stall_ns: started_stall_ns,
        })
    }

    /// One tick: sleep until the next frame is due, sample, publish.
    pub fn frame(&mut self) -> Result<(), RuntimeError> {
        let tick = match self.clock.wait() {
            Ok(t) => t,
            // A signal woke the sleep early: the next call sleeps again.
            Err(nix::errno::Errno::EINTR) => {
                self.waits.interrupted += 1;
                return Ok(());
            }
            Err(e) => return Err(RuntimeError::os("clock_nanosleep", e)),
        };
        let ride_s = tick.frame as f64 * FRAME_PERIOD_S;
        let (t_s, finished) = match self.at_end {
            AtEnd::Loop => (ride_s % self.duration_s.max(FRAME_PERIOD_S), false),
            AtEnd::Hold => (ride_s.min(self.duration_s), ride_s >= self.duration_s),
        };
        if let ScenarioFrame::Driver(d) = self.scenario.sample(t_s) {
            self.last = d;
        }
        let value = if self.started.poisoned() {
            self.last.poisoned()
        } else {
            self.last
        };
        let published = self.publ.publish_origin(tick.frame, value)?;
        let s = self.started.status.status_mut();
        s.frames_out += 1;
        s.frames_lost += tick.skipped;
        if tick.late_ns > self.overrun_ns {
            s.overruns += 1;
        }
        self.waits.observe_lateness(tick.late_ns, self.stall_ns);
        s.late_notifies = self.publ.late_notifies();
        s.last_latency_ns = published.saturating_sub(tick.scheduled_ns);
        s.max_latency_ns = s.max_latency_ns.max(s.last_latency_ns);
        let compute_ns = published.saturating_sub(tick.now_ns);
        self.started.status.tick_timing(tick.late_ns, compute_ns);
        self.started.status.set_state(if finished {
            ProcessState::Finished
        } else {
            ProcessState::Running
        });
        self.started.status.set_wait_stats(self.waits);
        self.started.status.frame_done()?;
        if self.frames > 0 && tick.frame + 1 >= self.frames {
            self.done = true;
        }
        Ok(())
    }

    /// Samples this process has loaned and sent so far (its data topic and
    /// its status topic); iceoryx2 makes one allocation per loan.
    pub fn samples_sent(&self) -> u64 {
        self.publ.sent() + self.started.status.published()
    }

    /// Run until a termination request (or `--frames`).
    pub fn run(mut self) -> anyhow::Result<()> {
        while !self.done && self.started.keep_running()? {
            self.frame()?;
        }
        self.started.stopping();
        Ok(())
    }
}

/// `hexacue node input`.
pub fn run(cfg: Config, args: &NodeArgs) -> anyhow::Result<()> {
    InputNode::new(cfg, args)?.run()
}
