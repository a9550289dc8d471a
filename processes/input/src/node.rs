//! The input process (`hexacue node input`): the graph's clock and its
//! source.
//!
//! Frame `k` is due at `start + k·20 ms` (`clock_nanosleep` with
//! `TIMER_ABSTIME`). Each frame polls the source `input.source` selects
//! ([`AnySource`]: a scenario, a joystick, OutSim telemetry) once with the
//! frame's scheduled time — non-blocking reads, no allocation — and
//! publishes what it gives: driver input on `driver_input` (scenario,
//! joystick; the dynamics consume it) or vehicle motion on `vehicle_motion`
//! (OutSim, motion scenarios; the graph then has no dynamics process,
//! `launch/outsim.toml`). After the data sample it publishes the source's
//! flags and counters on `input_source` ([`InputSourceState`], same `seq`),
//! and puts the total of rejected inputs in its status (`rejected`).
//!
//! A scenario is sampled at ride time `k·20 ms`, so the ride stays on
//! wall-clock time even when frames are skipped. A wake-up later than
//! `graph.overrun_threshold_ms` is an overrun; frames whose time passed
//! entirely are skipped (counted in `frames_lost`), never sent in a burst.
//! Every sample's origin time is its publish time.
//!
//! At the end of a scenario (`--at-end`): `hold` (default) keeps publishing
//! the last input and reports the `finished` state (the launcher then parks
//! and stops the graph); `loop` starts the ride again. A joystick or OutSim
//! never ends.

use hexacue_common::config::input::SourceKind;
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_NS;
use hexacue_common::wire::{
    DriverInput, InputSourceState, ProcessState, StageKind, Topic, VehicleMotion, INPUT_ANOMALIES,
    INPUT_REJECT_REASONS,
};
use hexacue_runtime::ports::{FramePublisher, WaitStats};
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::time::{monotonic_ns, FrameClock};
use hexacue_runtime::RuntimeError;

pub use crate::source::AtEnd;
use crate::source::{
    Anomaly, AnySource, OutputKind, RejectReason, Source, SourceFlags, SourceFrame, SourceOutput,
};
use crate::{Scenario, ScenarioKind};

// The wire's counter arrays follow the source's enums.
const _: () = assert!(RejectReason::COUNT == INPUT_REJECT_REASONS);
const _: () = assert!(Anomaly::COUNT == INPUT_ANOMALIES);

/// `--source`: overrides `input.source`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceArg {
    /// A scenario (`--scenario` or `input.scenario`).
    Scenario,
    /// A Linux joystick (`input.joystick`).
    Joystick,
    /// OutSim telemetry over UDP (`input.outsim`).
    Outsim,
}

impl From<SourceArg> for SourceKind {
    fn from(s: SourceArg) -> SourceKind {
        match s {
            SourceArg::Scenario => SourceKind::Scenario,
            SourceArg::Joystick => SourceKind::Joystick,
            SourceArg::Outsim => SourceKind::Outsim,
        }
    }
}

/// Options of `hexacue node input`.
#[derive(Debug, Clone, clap::Args)]
pub struct NodeArgs {
    /// Where the frames come from (overrides the config key `input.source`,
    /// default "scenario").
    #[arg(long, value_enum, value_name = "SOURCE")]
    pub source: Option<SourceArg>,
    /// Scenario for `input.source = "scenario"`: builtin:figure6 |
    /// builtin:random:SEED | a driver-input CSV file (overrides
    /// `input.scenario`). Vehicle-motion scenarios (builtin:sine,
    /// builtin:step) publish vehicle motion: a graph without dynamics.
    #[arg(long, value_name = "SPEC")]
    pub scenario: Option<String>,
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

impl NodeArgs {
    /// `cfg` with `--source` and `--scenario` applied.
    pub fn effective_config(&self, mut cfg: Config) -> Config {
        if let Some(s) = self.source {
            cfg.input.source = s.into();
        }
        if let Some(s) = &self.scenario {
            cfg.input.scenario = s.clone();
        }
        cfg
    }
}

/// The scenario of `spec`, refused unless it gives driver input (what the
/// graph's input process feeds the dynamics).
pub fn driver_scenario(spec: &str, cfg: &Config) -> anyhow::Result<Scenario> {
    let scenario = Scenario::parse(spec, cfg)?;
    if scenario.kind() != ScenarioKind::Driver {
        return Err(hexacue_common::UsageError(format!(
            "scenario `{spec}` gives vehicle motion, not driver input: the graph's input process \
             feeds the bicycle dynamics, so use builtin:figure6, builtin:random:SEED or a driver-input CSV \
             (vehicle-motion scenarios run in `hexacue sim`, or in a graph without dynamics)"
        ))
        .into());
    }
    Ok(scenario)
}

/// What the input process publishes with `cfg` (already
/// [`NodeArgs::effective_config`]): driver input or vehicle motion.
/// Loads the scenario (an error names `input.scenario`); opens nothing.
pub fn output_kind(cfg: &Config) -> anyhow::Result<OutputKind> {
    Ok(match cfg.input.source {
        SourceKind::Scenario => match Scenario::parse(&cfg.input.scenario, cfg)
            .map_err(crate::source::SourceError::Scenario)?
            .kind()
        {
            ScenarioKind::Driver => OutputKind::Driver,
            ScenarioKind::Motion => OutputKind::Motion,
        },
        SourceKind::Joystick => OutputKind::Driver,
        SourceKind::Outsim => OutputKind::Motion,
    })
}

/// The wire code of a source kind ([`InputSourceState::source`]).
pub fn source_code(kind: SourceKind) -> u32 {
    match kind {
        SourceKind::Scenario => 1,
        SourceKind::Joystick => 2,
        SourceKind::Outsim => 3,
    }
}

/// The source's flags and counters as the wire carries them.
pub fn source_state(source: u32, f: &SourceFrame) -> InputSourceState {
    let c = &f.counters;
    InputSourceState {
        source,
        flags: f.flags.0,
        accepted: c.accepted,
        rejected: c.rejected,
        anomalies: c.anomalies,
        lost: c.lost,
        reopens: c.reopens,
        open_failures: c.open_failures,
        read_errors: c.read_errors,
    }
}

/// The data publisher: one of the two topics, fixed by the source.
#[derive(Debug)]
enum Output {
    Driver(FramePublisher<DriverInput>, DriverInput),
    Motion(FramePublisher<VehicleMotion>, VehicleMotion),
}

/// The input process: the source, the clock and the publishers.
#[derive(Debug)]
pub struct InputNode {
    started: Started,
    out: Output,
    state_pub: FramePublisher<InputSourceState>,
    source: AnySource,
    source_code: u32,
    clock: FrameClock,
    overrun_ns: u64,
    frames: u64,
    done: bool,
    waits: WaitStats,
    stall_ns: u64,
    last_state: InputSourceState,
}

impl InputNode {
    /// Set up the source (load the scenario, bind the OutSim socket; a
    /// joystick is opened on the first frame), join the graph and open the
    /// ports (the process is then `ready`); the first frame is due one
    /// period later.
    pub fn new(cfg: Config, args: &NodeArgs) -> anyhow::Result<Self> {
        let cfg = args.effective_config(cfg);
        let source = AnySource::from_config(&cfg, args.at_end)?;
        let kind = cfg.input.source;
        let mut started = start(cfg, &args.process, StageKind::Input)?;
        let deadline = started.cfg.graph.deadline_ns();
        let out = match source.output_kind() {
            OutputKind::Driver => Output::Driver(
                FramePublisher::create(&started.graph, deadline)?,
                DriverInput::default(),
            ),
            OutputKind::Motion => Output::Motion(
                FramePublisher::create(&started.graph, deadline)?,
                crate::source::rest_motion(),
            ),
        };
        let state_pub =
            FramePublisher::create_named(&started.graph, InputSourceState::SERVICE, 1, None)?;
        started.ready()?;
        tracing::info!(source = ?kind, output = ?source.output_kind(), "input started");
        let stall_ns = started.cfg.graph.stall_threshold_ns();
        Ok(InputNode {
            overrun_ns: (started.cfg.graph.overrun_threshold_ms * 1e6) as u64,
            started,
            out,
            state_pub,
            source,
            source_code: source_code(kind),
            clock: FrameClock::new(monotonic_ns() + FRAME_PERIOD_NS, FRAME_PERIOD_NS),
            frames: args.frames,
            done: false,
            waits: WaitStats::default(),
            stall_ns,
            last_state: InputSourceState::default(),
        })
    }

    /// One tick: sleep until the next frame is due, poll the source,
    /// publish the frame and the source's state.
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
        let f = self.source.poll(tick.scheduled_ns);
        let finished = f.flags.has(SourceFlags::ENDED);
        let poisoned = self.started.poisoned();
        let published = match (&mut self.out, f.output) {
            (Output::Driver(p, last), out) => {
                if let SourceOutput::Driver(d) = out {
                    *last = d;
                }
                let v = if poisoned { last.poisoned() } else { *last };
                p.publish_origin(tick.frame, v)?
            }
            (Output::Motion(p, last), out) => {
                if let SourceOutput::Motion(m) = out {
                    *last = m;
                }
                let v = if poisoned { last.poisoned() } else { *last };
                p.publish_origin(tick.frame, v)?
            }
        };
        self.last_state = source_state(self.source_code, &f);
        self.state_pub
            .publish(tick.frame, published, self.last_state)?;
        let late_notifies = match &self.out {
            Output::Driver(p, _) => p.late_notifies(),
            Output::Motion(p, _) => p.late_notifies(),
        };
        let s = self.started.status.status_mut();
        s.frames_out += 1;
        s.frames_lost += tick.skipped;
        s.rejected = f.counters.rejected_total();
        if tick.late_ns > self.overrun_ns {
            s.overruns += 1;
        }
        self.waits.observe_lateness(tick.late_ns, self.stall_ns);
        s.late_notifies = late_notifies;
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

    /// What the input publishes (fixed by its source).
    pub fn output_kind(&self) -> OutputKind {
        self.source.output_kind()
    }

    /// The source's flags and counters of the last frame.
    pub fn source_state(&self) -> &InputSourceState {
        &self.last_state
    }

    /// Samples this process has loaned and sent so far (its data topic, the
    /// source state and its status topic); iceoryx2 makes one allocation
    /// per loan.
    pub fn samples_sent(&self) -> u64 {
        let data = match &self.out {
            Output::Driver(p, _) => p.sent(),
            Output::Motion(p, _) => p.sent(),
        };
        data + self.state_pub.sent() + self.started.status.published()
    }

    /// Run until a termination request (or `--frames`).
    pub fn run(mut self) -> anyhow::Result<()> {
        while !self.done && self.started.keep_running()? {
            self.frame()?;
        }
        let s = self.last_state;
        tracing::info!(
            accepted = s.accepted,
            rejected = s.rejected.iter().sum::<u64>(),
            lost = s.lost,
            reopens = s.reopens,
            "input stopped"
        );
        self.started.stopping();
        Ok(())
    }
}

/// `hexacue node input`.
pub fn run(cfg: Config, args: &NodeArgs) -> anyhow::Result<()> {
    InputNode::new(cfg, args)?.run()
}
