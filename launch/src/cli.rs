//! Argument parsing, logging set-up and dispatch: the `main` of `hexacue`
//! and of every process of the graph (`hexacue node <stage>`). Every
//! command is one call into a library: the launcher (`run`, `ctl`, `node`),
//! the sim, the report, the tools (`bench`, `soak`, `top`, `input probe`).

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use hexacue_common::config::{Config, ConfigError};
use hexacue_launcher::node::NodeCommand;
use hexacue_launcher::StackConfig;
use hexacue_report::{export, report};
use hexacue_sim::command as sim;
use hexacue_sim::{bench_cue, tune};
use hexacue_tools::{bench, probe, soak, top};

use crate::{exit, geometry_cmd};
use hexacue_launcher::{ctl, run};

/// hexacue — real-time motion-drive stack for Stewart–Gough motion simulators.
#[derive(Debug, Parser)]
#[command(name = "hexacue", version, about, propagate_version = true)]
pub struct Cli {
    /// Options shared by every command.
    #[command(flatten)]
    pub global: GlobalArgs,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// `--config FILE`, repeatable `--set key=value` and `--log FILTER`,
/// accepted by every command (and passed on by `hexacue run` to its
/// processes).
#[derive(Debug, Clone, Default, Args)]
pub struct GlobalArgs {
    /// TOML config file merged over the built-in default.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one key: dotted path, value in TOML syntax
    /// (e.g. --set washout.tilt.omega_rad_s=[4.0,4.0]); repeatable.
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Log filter (overrides the config key `log.filter`, default "warn"):
    /// a level (error, warn, info, debug, trace, off) or target=level
    /// directives, e.g. "info,hexacue_runtime=debug".
    #[arg(long, global = true, value_name = "FILTER")]
    pub log: Option<String>,
}

impl GlobalArgs {
    /// The effective, validated config, and a note per key that moved (an
    /// old name read as its new one).
    pub fn load_noting(&self) -> Result<(Config, Vec<String>), ConfigError> {
        Config::load_noting(self.config.as_deref(), &self.sets)
    }

    /// What the launcher passes on to every process it starts.
    pub fn stack(&self) -> StackConfig {
        StackConfig {
            config: self.config.clone(),
            sets: self.sets.clone(),
            log: self.log.clone(),
        }
    }
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Inspect the configuration.
    #[command(subcommand)]
    Config(ConfigCommand),
    /// Stewart–Gough kinematics of the configured platform.
    #[command(subcommand)]
    Kinematics(geometry_cmd::KinematicsCommand),
    /// Print the single-axis limits of the configured platform.
    Workspace(geometry_cmd::WorkspaceArgs),
    /// Offline simulator: the chain of the graph (dynamics → washout →
    /// supervisor → servo) in one process, in lock-step.
    Sim(sim::SimArgs),
    /// Run the process graph from a launch file (default: the built-in
    /// launch/default.toml on the figure6 ride).
    Run(run::RunArgs),
    /// The control panel of a running graph: engage, park, estop, reset,
    /// status; live washout parameters (set, get) and presets.
    Ctl(ctl::CtlArgs),
    /// The graph under random faults and background load, run after run:
    /// recoveries, limit violations, detection and recovery times.
    Soak(soak::SoakArgs),
    /// A recording as CSV (the `hexacue sim --out` columns per frame).
    Export(export::ExportArgs),
    /// Plots (PNG, SVG) and an index.html of a recording or a sim CSV,
    /// with the paper's figures and the cue-quality scores.
    Report(report::ReportArgs),
    /// Live monitor of a running graph (terminal UI).
    Top(top::TopArgs),
    /// Benchmarks: `bench jitter`, the graph's timing against a probe and a
    /// bare iceoryx2 chain measured in the same run; `bench cue`, the cue
    /// quality of every washout variant on a named ride set.
    Bench(BenchCli),
    /// Tune the washout for the configured rig: CMA-ES on the training
    /// rides of a ride set under the workspace constraints; writes a preset.
    Tune(tune::TuneArgs),
    /// Input sources: `hexacue input probe --device PATH | --outsim ADDR`.
    #[command(subcommand)]
    Input(probe::InputCommand),
    /// Run one process of the graph (what `hexacue run` starts; for
    /// launch/manual.sh and debugging).
    #[command(subcommand, hide = true)]
    Node(NodeCommand),
}

/// `hexacue bench ...`: the tools' benchmarks and the cue benchmark (in
/// the sim crate).
#[derive(Debug, Args)]
pub struct BenchCli {
    /// Which benchmark.
    #[command(subcommand)]
    pub command: BenchCliCommand,
}

/// `hexacue bench` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCliCommand {
    /// Every ride of a named ride set (default cue-set-v1) under every
    /// washout variant (modes, presets): perceived-error scores, workspace
    /// use, limits, supervisor interventions, washout compute time; a
    /// Markdown table and JSON.
    Cue(bench_cue::CueBenchArgs),
    /// The tools' benchmarks.
    #[command(flatten)]
    Tools(bench::BenchCommand),
}

/// `hexacue config ...`
#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the full effective config (default + file + --set) as TOML.
    Dump,
}

/// Run the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    let program = match &cli.command {
        Command::Node(n) => hexacue_runtime::process::process_name(n.stage()),
        _ => "hexacue".to_string(),
    };
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => exit::report(&program, &e),
    }
}

/// Install the tracing subscriber (stderr) with `filter`; a filter that does
/// not parse is a config error naming where it came from.
pub fn init_tracing(filter: &str, from_flag: bool) -> Result<(), ConfigError> {
    let f = tracing_subscriber::EnvFilter::try_new(filter).map_err(|e| {
        ConfigError::invalid(
            if from_flag { "--log" } else { "log.filter" },
            format!("{filter:?}"),
            format!("a tracing filter such as \"warn\" or \"info,hexacue_runtime=debug\" ({e})"),
        )
    })?;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(f)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    Ok(())
}

fn dispatch(cli: Cli) -> Result<i32> {
    let mut global = cli.global.clone();
    if let Command::Sim(args) = &cli.command {
        global.sets.extend(args.config_overrides()?);
    }
    if let Some(log) = &global.log {
        // Before the config, so a config error can still be logged.
        init_tracing(log, true)?;
    }
    let (cfg, moved) = global.load_noting()?;
    if global.log.is_none() {
        init_tracing(&cfg.log.filter, false)?;
    }
    // Once, by the command the user typed (a graph's processes get the same
    // config from the launcher, which has warned already).
    if !matches!(cli.command, Command::Node(_)) {
        for note in &moved {
            tracing::warn!("{note}");
        }
    }
    match cli.command {
        Command::Config(ConfigCommand::Dump) => {
            print!("{}", cfg.to_toml_string());
            Ok(exit::OK)
        }
        Command::Kinematics(k) => geometry_cmd::kinematics(&cfg, k),
        Command::Workspace(w) => geometry_cmd::workspace(&cfg, w),
        Command::Sim(args) => sim::run(&cfg, &args),
        Command::Run(args) => run::run_command(args, &global.stack()),
        Command::Ctl(args) => ctl::ctl_command(args),
        Command::Soak(args) => soak::run(&cfg, &args),
        Command::Export(args) => export::export_command(&args),
        Command::Report(args) => report::report_command(&args),
        Command::Top(args) => top::top_command(&args),
        Command::Bench(BenchCli {
            command: BenchCliCommand::Cue(args),
        }) => bench_cue::run(&cfg, &args),
        Command::Bench(BenchCli {
            command: BenchCliCommand::Tools(command),
        }) => bench::bench_command(bench::BenchArgs { command }, &global.stack()),
        Command::Tune(args) => tune::run(&cfg, &args),
        Command::Input(probe::InputCommand::Probe(args)) => probe::run(&cfg, &args),
        Command::Node(node) => node.run(cfg).map(|()| exit::OK),
    }
}
