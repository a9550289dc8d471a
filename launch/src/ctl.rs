//! `hexacue ctl engage|park|estop|reset|status`: a minimal client of the
//! supervisor's control service, and a status view of a running graph.
//!
//! Exit status: 0 when the supervisor accepted the command (or for
//! `status`), 1 when it refused it or no supervisor answered, 2 for usage
//! errors.

use std::time::Duration;

use anyhow::{Context, Result};
use hexacue_common::wire::{
    status_service, ControlCommand, ControlResponse, ProcessState, ProcessStatus, StageKind,
    SupervisorFault, SupervisorState,
};
use hexacue_runtime::cleanup::alive_node_names;
use hexacue_runtime::control::ControlClient;
use hexacue_runtime::graph::{validate_prefix, Graph, DEFAULT_PREFIX};
use hexacue_runtime::ports::FrameSubscriber;
use hexacue_runtime::time::monotonic_ns;

use hexacue_common::UsageError;

/// `hexacue ctl` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct CtlArgs {
    /// What to ask the supervisor.
    #[arg(value_enum)]
    pub command: CtlCommand,
    /// Graph prefix (as given to `hexacue run --prefix` or the processes).
    #[arg(long, default_value = DEFAULT_PREFIX, value_name = "PREFIX")]
    pub prefix: String,
    /// How long to wait for the supervisor's answer, ms.
    #[arg(long, default_value_t = 1000, value_name = "MS")]
    pub timeout_ms: u64,
}

/// The control commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CtlCommand {
    /// Enable the drives and ramp to the live command.
    Engage,
    /// Ramp to the park pose and disable the drives.
    Park,
    /// Disable the drives at once; latches a fault.
    Estop,
    /// Clear a latched fault.
    Reset,
    /// Print the supervisor state and every process's status.
    Status,
}

impl CtlCommand {
    fn wire(self) -> ControlCommand {
        match self {
            CtlCommand::Engage => ControlCommand::Engage,
            CtlCommand::Park => ControlCommand::Park,
            CtlCommand::Estop => ControlCommand::Estop,
            CtlCommand::Reset => ControlCommand::Reset,
            CtlCommand::Status => ControlCommand::Status,
        }
    }
}

/// One line describing a control answer.
pub fn describe(r: &ControlResponse) -> String {
    let state = SupervisorState::from_code(r.state).map_or("?", |s| s.name());
    let fault = SupervisorFault::from_code(r.fault).map_or("?", |f| f.name());
    format!(
        "supervisor: {state} (fault: {fault}, engage requested: {}, transitions: {}, interventions: {}, rejected: {})",
        if r.engage_requested == 1 { "yes" } else { "no" },
        r.transitions,
        r.interventions,
        r.rejected
    )
}

/// Run `hexacue ctl`.
pub fn ctl_command(args: CtlArgs) -> Result<i32> {
    validate_prefix(&args.prefix).map_err(|e| UsageError(e.to_string()))?;
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let node_name = format!("ctl{}", std::process::id());
    let graph = Graph::join(&args.prefix, &node_name).context("joining the graph")?;
    let client = ControlClient::create(&graph)?;
    let answer = client.request(args.command.wire(), Duration::from_millis(args.timeout_ms));
    if args.command == CtlCommand::Status {
        print_processes(&graph, &args.prefix, &node_name)?;
    }
    let r = answer.with_context(|| format!("graph `{}`", args.prefix))?;
    println!(
        "{}: {}",
        if r.accepted == 1 {
            "accepted"
        } else {
            "refused"
        },
        describe(&r)
    );
    Ok(if r.accepted == 1 { 0 } else { 1 })
}

/// The newest status of the process `name`, waiting up to `wait` for one
/// (a new subscriber gets the topic's last sample at its next publish).
pub fn read_status(graph: &Graph, name: &str, wait: Duration) -> Result<Option<ProcessStatus>> {
    let mut sub =
        FrameSubscriber::<ProcessStatus>::create_named(graph, &status_service(name), 1, 1, None)?;
    let end = monotonic_ns() + wait.as_nanos() as u64;
    loop {
        if let Some(f) = sub.take_latest()? {
            return Ok(Some(f.value));
        }
        if monotonic_ns() > end {
            return Ok(None);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn print_processes(graph: &Graph, prefix: &str, me: &str) -> Result<()> {
    let mut names = alive_node_names(prefix)?;
    names.retain(|n| n != me && !n.starts_with("ctl") && !n.starts_with("launcher"));
    names.sort();
    println!("graph `{prefix}`: {} process(es)", names.len());
    for name in names {
        match read_status(graph, &name, Duration::from_millis(400))? {
            Some(s) => println!("  {}", status_line(&name, &s)),
            None => println!("  {name:<11} (no status)"),
        }
    }
    Ok(())
}

/// One process's status as a line.
pub fn status_line(name: &str, s: &ProcessStatus) -> String {
    let stage = StageKind::from_code(s.stage).map_or("?", |k| k.name());
    let state = ProcessState::from_code(s.state).map_or("?", |k| k.name());
    let mut line = format!(
        "{name:<11} {stage:<10} {state:<9} in {:>7} out {:>7} misses {:>4} lost {:>4} overruns {:>3} latency {:>6.3} ms (max {:.3})",
        s.frames_in,
        s.frames_out,
        s.deadline_misses,
        s.frames_lost,
        s.overruns,
        s.last_latency_ns as f64 * 1e-6,
        s.max_latency_ns as f64 * 1e-6,
    );
    if s.stage == StageKind::Kinematics.code() {
        let sup = SupervisorState::from_code(s.supervisor_state).map_or("?", |k| k.name());
        line.push_str(&format!(
            " supervisor {sup} feedback-misses {} interventions {} rejected {}",
            s.feedback_misses, s.interventions, s.rejected
        ));
    }
    line
}
