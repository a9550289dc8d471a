//! What every process of the graph does before its loop: real-time
//! settings, its process name, joining the graph, the status reporter.
//!
//! A process is `hexacue node <stage> [OPTIONS]` (started by `hexacue run`
//! from its own executable, or by hand). The `hexacue` command line parses
//! the options, loads the config (`--config`, `--set`), sets up logging
//! (`--log` or `log.filter`) and maps errors to exit codes in one place;
//! this module takes over from there.

use std::ffi::CString;

use hexacue_common::config::Config;
use hexacue_common::wire::{ProcessState, StageKind};

use crate::error::RuntimeError;
use crate::graph::{validate_prefix, Graph, DEFAULT_PREFIX};
use crate::rt::{RtRequest, WarnOnce};
use crate::signals::StopSignal;
use crate::status::StatusReporter;

/// Options shared by the processes of the graph (`hexacue node <stage>`).
/// The config (`--config`, `--set`) and the log filter (`--log`) are the
/// global options of `hexacue`.
#[derive(Debug, Clone, clap::Args)]
pub struct ProcessArgs {
    /// Graph prefix: iceoryx2 file prefix and first part of every service
    /// name. Processes see each other only with the same prefix.
    #[arg(long, default_value = DEFAULT_PREFIX, value_name = "PREFIX")]
    pub prefix: String,
    /// Process name: node name and status topic `status/<NAME>` (default:
    /// the stage name).
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Run under SCHED_FIFO at this priority (1–99) where permitted.
    #[arg(long, value_name = "PRIO", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub rt_priority: Option<u8>,
    /// Pin to these CPUs (comma-separated) where permitted.
    #[arg(long, value_name = "CPU,..", value_delimiter = ',')]
    pub cpus: Vec<usize>,
    /// Lock all memory (mlockall) where permitted.
    #[arg(long)]
    pub mlockall: bool,
}

impl Default for ProcessArgs {
    fn default() -> Self {
        ProcessArgs {
            prefix: DEFAULT_PREFIX.to_string(),
            name: None,
            rt_priority: None,
            cpus: Vec::new(),
            mlockall: false,
        }
    }
}

/// A process that has joined its graph.
#[derive(Debug)]
pub struct Started {
    /// The effective, validated config.
    pub cfg: Config,
    /// The node on the graph.
    pub graph: Graph,
    /// Termination requests.
    pub stop: StopSignal,
    /// The status reporter (state `Starting`; set `Ready` once the ports
    /// are up).
    pub status: StatusReporter,
}

/// The name a stage's process shows in `ps`, `top` and `/proc/PID/comm`:
/// `hexacue-<stage>` (the kernel keeps 15 bytes: `hexacue-kinemat`).
pub fn process_name(stage: StageKind) -> String {
    format!("hexacue-{}", stage.name())
}

/// Name the calling thread (the process, when called from `main`'s thread)
/// with `PR_SET_NAME`.
pub fn set_process_name(name: &str) -> Result<(), RuntimeError> {
    let c = CString::new(name.replace('\0', "")).unwrap_or_default();
    nix::sys::prctl::set_name(&c).map_err(|e| RuntimeError::os("prctl(PR_SET_NAME)", e))
}

/// Block termination signals, name the process, apply the real-time
/// settings, join the graph and create the status reporter.
pub fn start(cfg: Config, args: &ProcessArgs, stage: StageKind) -> Result<Started, RuntimeError> {
    let stop = StopSignal::install()?;
    if let Err(e) = set_process_name(&process_name(stage)) {
        tracing::warn!(error = %e, "cannot set the process name");
    }
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Warn);
    validate_prefix(&args.prefix)?;
    let mut warn = WarnOnce::default();
    RtRequest {
        priority: args.rt_priority,
        cpus: args.cpus.clone(),
        mlockall: args.mlockall,
    }
    .apply_self(&mut warn);
    let name = args
        .name
        .clone()
        .unwrap_or_else(|| stage.name().to_string());
    let graph = Graph::join(&args.prefix, &name)?;
    let status = StatusReporter::create(&graph, stage, cfg.graph.status_every_frames)?;
    tracing::info!(stage = stage.name(), name = %name, prefix = %args.prefix, pid = std::process::id(), "joined graph");
    Ok(Started {
        cfg,
        graph,
        stop,
        status,
    })
}

impl Started {
    /// Mark the process ready (ports are up) and publish that at once.
    pub fn ready(&mut self) -> Result<(), RuntimeError> {
        self.status.set_state(ProcessState::Ready);
        self.status.publish_now()
    }

    /// Publish a final `Stopping` status.
    pub fn stopping(&mut self) {
        self.status.set_state(ProcessState::Stopping);
        let _ = self.status.publish_now();
    }

    /// True once a termination signal arrived.
    pub fn stop_requested(&mut self) -> bool {
        self.stop.requested().is_some()
    }

    /// Whether the loop goes on: `Ok(false)` after a termination signal,
    /// an error when a fault injection asked the process to fail (SIGUSR1).
    pub fn keep_running(&mut self) -> Result<bool, RuntimeError> {
        if self.stop.requested().is_some() {
            return Ok(false);
        }
        if self.stop.exit_requested() {
            return Err(RuntimeError::InjectedExit);
        }
        Ok(true)
    }

    /// A fault injection asks for poisoned (NaN) output now (SIGUSR2).
    pub fn poisoned(&self) -> bool {
        self.stop.poisoned(crate::time::monotonic_ns())
    }
}
