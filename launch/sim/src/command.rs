//! `hexacue sim`: the offline simulator's command, on top of the rest of
//! this crate (the chain, its record and summary, the cue table, the
//! sweep).

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_input::Scenario;

use crate::chain::Chain;
use crate::summary::Summary;
use crate::{cue, record, sweep};

use hexacue_common::UsageError;

/// Washout mode selected on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WashoutMode {
    /// Classical washout with the configured fixed parameters.
    Fixed,
    /// Fuzzy real-time tuning of cutoffs, tilt-rate limit and scale.
    Fuzzy,
    /// Model-predictive cueing (`[washout.mpc]`).
    Mpc,
}

/// `hexacue sim` arguments.
#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    /// `builtin:figure6` | `builtin:sine` | `builtin:step` | FILE.csv (driver
    /// inputs `t_s,steer_rad,pedal_torque_nm,brake` or vehicle motion
    /// `t_s,f_x,f_y,f_z,w_x,w_y,w_z`).
    #[arg(long, default_value = "builtin:figure6")]
    pub scenario: String,
    /// Washout mode (overrides `washout.mode`).
    #[arg(long, value_enum)]
    pub washout: Option<WashoutMode>,
    /// Simulated time, s (default: the scenario's own length).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Leave the servo-drive emulator out (ideal drives: the platform is
    /// where the supervisor commands it).
    #[arg(long)]
    pub no_servo: bool,
    /// Write one CSV row per frame to FILE.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// `builtin:sine`/`step` axis (overrides `sim.sine.axis` / `sim.step.axis`).
    #[arg(long, value_name = "x|y|z")]
    pub axis: Option<String>,
    /// `builtin:sine` frequency, Hz (overrides `sim.sine.frequency_hz`).
    #[arg(long, value_name = "HZ")]
    pub frequency: Option<f64>,
    /// `builtin:sine`/`step` amplitude, m/s² (overrides `sim.*.amplitude_mps2`).
    #[arg(long, value_name = "MPS2")]
    pub amplitude: Option<f64>,
    /// Frequency sweep (the paper's Fig. 13): `builtin:sine` at each
    /// `--frequencies` value in both washout modes (or the `--washout`
    /// one); prints amplitude ratio and phase lead, `--out` writes them as
    /// CSV.
    #[arg(long)]
    pub sweep: bool,
    /// Frequencies of `--sweep`, Hz, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "HZ,..")]
    pub frequencies: Vec<f64>,
    /// Score every built-in scenario in both washout modes and print the
    /// cue-quality table (docs/cueing.md).
    #[arg(long)]
    pub cue_table: bool,
}

impl SimArgs {
    /// The `--set` overrides these flags stand for, applied after the user's.
    /// A scenario flag given with a scenario it does not apply to is an error.
    pub fn config_overrides(&self) -> Result<Vec<String>, UsageError> {
        let is_sine = self.scenario == "builtin:sine";
        let is_step = self.scenario == "builtin:step";
        let refuse = |flag: &str, allowed: &str| {
            Err(UsageError(format!(
                "{flag} applies only to {allowed}, not to --scenario {}",
                self.scenario
            )))
        };
        if (self.axis.is_some() || self.amplitude.is_some()) && !(is_sine || is_step) {
            let flag = if self.axis.is_some() {
                "--axis"
            } else {
                "--amplitude"
            };
            return refuse(flag, "builtin:sine and builtin:step");
        }
        if self.frequency.is_some() && !is_sine {
            return refuse("--frequency", "builtin:sine");
        }
        let mut sets = Vec::new();
        if let Some(m) = self.washout {
            let name = match m {
                WashoutMode::Fixed => "fixed",
                WashoutMode::Fuzzy => "fuzzy",
                WashoutMode::Mpc => "mpc",
            };
            sets.push(format!("washout.mode=\"{name}\""));
        }
        let which = if is_step { "step" } else { "sine" };
        if let Some(a) = &self.axis {
            sets.push(format!("sim.{which}.axis=\"{a}\""));
        }
        if let Some(f) = self.frequency {
            sets.push(format!("sim.sine.frequency_hz={f:?}"));
        }
        if let Some(a) = self.amplitude {
            sets.push(format!("sim.{which}.amplitude_mps2={a:?}"));
        }
        Ok(sets)
    }
}

/// Run the simulator and print its summary.
pub fn run(cfg: &Config, args: &SimArgs) -> Result<i32> {
    if args.cue_table {
        let rows = cue::builtin_rows(cfg)?;
        print!("{}", cue::markdown(&rows));
        return Ok(0);
    }
    if args.sweep {
        return run_sweep(cfg, args);
    }
    let scenario = Scenario::parse(&args.scenario, cfg)?;
    let duration = match args.duration {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            return Err(UsageError(format!(
                "--duration {d}: must be a positive number of seconds"
            ))
            .into())
        }
        Some(d) => d,
        None => scenario.duration_s(),
    };
    let frames = (duration / FRAME_PERIOD_S).round().max(1.0) as u64;
    let mut chain = Chain::new(cfg, scenario)?;
    if !args.no_servo {
        chain = chain.with_servo(cfg)?;
    }
    let mut summary = Summary::new(chain.platform(), cfg);
    let mut csv = match &args.out {
        Some(p) => Some(record::CsvWriter::new(
            BufWriter::new(File::create(p).with_context(|| format!("creating {}", p.display()))?),
            !args.no_servo,
        )?),
        None => None,
    };
    let started = Instant::now();
    // Only the columns the cue scores need are kept, not every record: a
    // long ride's records would grow to hundreds of MB and page faults on
    // fresh memory made each frame dearer the longer the ride.
    let mut cue = cue::CueColumns::with_capacity(frames as usize);
    let mut sink = |r: &crate::chain::FrameRecord| -> Result<()> {
        summary.add(r);
        if let Some(w) = csv.as_mut() {
            w.row(r).context("writing the CSV")?;
        }
        cue.push(r);
        Ok(())
    };
    if frames >= PIPELINE_FRAMES {
        chain = pipelined(chain, frames, &mut sink)?;
    } else {
        for _ in 0..frames {
            sink(&chain.step())?;
        }
    }
    if let Some(w) = csv {
        w.finish().context("writing the CSV")?;
    }
    let wall = started.elapsed().as_secs_f64();
    summary.finish(chain.supervisor(), chain.motion_rejected());
    summary.set_mpc(chain.washout().mpc_stats());
    let mode = format!("{:?}", cfg.washout.mode).to_lowercase();
    println!("scenario: {} (washout {mode})", chain.scenario().name());
    print!("{}", summary.report());
    if let Some(b) = chain.bicycle() {
        println!(
            "bicycle: falls {} (a capsize: the rider falls, slides to a stop and rides on)",
            b.status().falls
        );
    }
    let scores = cue::scores_of(&cue.into_table(), cfg)?;
    print!("{}", cue::describe(&scores));
    let simulated = frames as f64 * FRAME_PERIOD_S;
    println!(
        "wall time: {:.3} s ({:.0}× real time)",
        wall,
        if wall > 0.0 {
            simulated / wall
        } else {
            f64::INFINITY
        }
    );
    Ok(0)
}

/// Rides at least this long (frames) run the chain's halves on two threads.
const PIPELINE_FRAMES: u64 = 5_000;

/// Frames a batch carries from the first half's thread to the second.
const BATCH: usize = 512;

/// Run `frames` frames of `chain` with its halves on two threads: the
/// scenario, dynamics and washout on one, the supervisor, drives and
/// `sink` on this one, in batches of [`BATCH`] cues (two batches in flight,
/// their buffers recycled). The records reach `sink` in order and are the
/// same as those of `frames` calls of [`Chain::step`]. An error of `sink`
/// stops both.
fn pipelined(
    chain: Chain,
    frames: u64,
    sink: &mut dyn FnMut(&crate::chain::FrameRecord) -> Result<()>,
) -> Result<Chain> {
    use std::sync::mpsc::sync_channel;
    let (mut front, mut back) = chain.into_halves();
    let (full_tx, full_rx) = sync_channel::<Vec<crate::chain::Cue>>(2);
    let (empty_tx, empty_rx) = sync_channel::<Vec<crate::chain::Cue>>(3);
    for _ in 0..3 {
        empty_tx
            .send(Vec::with_capacity(BATCH))
            .expect("room for the buffers");
    }
    let result = std::thread::scope(|s| {
        let producer = s.spawn(move || {
            let mut left = frames;
            while left > 0 {
                let Ok(mut batch) = empty_rx.recv() else {
                    break; // the consumer stopped
                };
                batch.clear();
                let n = left.min(BATCH as u64);
                for _ in 0..n {
                    batch.push(front.step());
                }
                left -= n;
                if full_tx.send(batch).is_err() {
                    break;
                }
            }
            front
        });
        let mut outcome = Ok(());
        'consume: for batch in full_rx.iter() {
            for c in &batch {
                if let Err(e) = sink(&back.step(c)) {
                    outcome = Err(e);
                    break 'consume;
                }
            }
            // The producer may have finished: a failed send is no error.
            let _ = empty_tx.send(batch);
        }
        drop(full_rx);
        drop(empty_tx);
        let front = producer.join().expect("the chain's first half panicked");
        outcome.map(|()| front)
    });
    result.map(|front| Chain::from_halves(front, back))
}

fn run_sweep(cfg: &Config, args: &SimArgs) -> Result<i32> {
    let freqs: Vec<f64> = if args.frequencies.is_empty() {
        sweep::DEFAULT_FREQUENCIES.to_vec()
    } else {
        args.frequencies.clone()
    };
    if let Some(bad) = freqs
        .iter()
        .find(|f| !(f.is_finite() && **f > 0.0 && **f <= 10.0))
    {
        return Err(UsageError(format!("--frequencies: {bad} Hz is not in (0, 10]")).into());
    }
    let modes: Vec<bool> = match args.washout {
        Some(WashoutMode::Fixed) => vec![false],
        Some(WashoutMode::Fuzzy) => vec![true],
        Some(WashoutMode::Mpc) => {
            return Err(UsageError(
                "--sweep --washout mpc: the sweep compares the fixed and fuzzy filters; \
                 allowed: --washout fixed or fuzzy, or none for both"
                    .into(),
            )
            .into())
        }
        None => vec![false, true],
    };
    let points = sweep::sweep(cfg, &freqs, &modes)?;
    println!(
        "frequency sweep of builtin:sine ({} m/s² on {}): platform cue vs input",
        cfg.sim.sine.amplitude_mps2, cfg.sim.sine.axis
    );
    println!(
        "{:>8}  {:<5}  {:>9}  {:>10}  {:>11}",
        "f (Hz)", "mode", "ratio", "lead (deg)", "min gap (mm)"
    );
    for p in &points {
        println!(
            "{:>8.3}  {:<5}  {:>9.3}  {:>10.1}  {:>11.1}",
            p.frequency_hz,
            if p.fuzzy { "fuzzy" } else { "fixed" },
            p.amplitude_ratio,
            p.phase_lead_deg,
            1000.0 * p.min_leg_gap_m
        );
    }
    if let Some(path) = &args.out {
        std::fs::write(path, sweep::csv(&points))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two-thread run gives the records of the one-thread run, in order,
    /// a last partial batch included; an error of the sink stops it.
    #[test]
    fn the_pipelined_chain_gives_the_same_records_in_order() {
        let cfg = Config::default();
        let frames = PIPELINE_FRAMES + 7;
        let chain = || {
            Chain::new(
                &cfg,
                Scenario::parse("builtin:random:7", &cfg).expect("ride"),
            )
        };
        let mut one = chain().expect("chain");
        let expected: Vec<String> = (0..frames).map(|_| format!("{:?}", one.step())).collect();
        let mut got = Vec::new();
        let two = pipelined(chain().expect("chain"), frames, &mut |r| {
            got.push(format!("{r:?}"));
            Ok(())
        })
        .expect("run");
        assert_eq!(got.len(), expected.len());
        assert!(got == expected, "the records differ");
        assert_eq!(two.supervisor().state(), one.supervisor().state());
        let mut seen = 0;
        let failed = pipelined(chain().expect("chain"), frames, &mut |_| {
            seen += 1;
            if seen == 1000 {
                anyhow::bail!("disk full")
            }
            Ok(())
        });
        assert!(failed.is_err_and(|e| e.to_string() == "disk full"));
        assert_eq!(seen, 1000);
    }
}
