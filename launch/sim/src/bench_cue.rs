//! `hexacue bench cue`: every ride of a named ride set ([`crate::rides`])
//! under every washout variant — a mode of the config (`fixed`, `fuzzy`,
//! any later `washout.mode`) or a preset file — scored by what the rider
//! perceives ([`hexacue_analysis::scores`]), with the workspace
//! constraints and the washout's measured compute time; a Markdown table
//! on stdout and every figure in JSON (`--json FILE`).
//!
//! The rides run on ideal drives (the scores are of the washout's cue, as
//! `hexacue sim --cue-table`), spread over the cores
//! ([`parallel_map`]). Deterministic but for the compute times.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use hexacue_analysis::scores::{CueScores, CHANNELS};
use hexacue_common::config::Config;
use hexacue_common::UsageError;
use hexacue_input::Scenario;

use crate::chain::Chain;
use crate::cue::{scores_of, CueColumns};
use crate::rides::{frames_of, ride_set, select, Ride, Split, CUE_SET_V1};
use crate::summary::Summary;

/// `hexacue bench cue`.
#[derive(Debug, Clone, clap::Args)]
pub struct CueBenchArgs {
    /// The ride set.
    #[arg(long, default_value = CUE_SET_V1, value_name = "NAME")]
    pub ride_set: String,
    /// Only these rides of the set (comma-separated names; default all).
    #[arg(long, value_delimiter = ',', value_name = "RIDE,...")]
    pub rides: Vec<String>,
    /// Washout modes to run, each the config with `washout.mode` set to it
    /// (comma-separated; any value `washout.mode` accepts).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "fixed,fuzzy",
        value_name = "MODE,..."
    )]
    pub modes: Vec<String>,
    /// A preset as one more variant: NAME=FILE, FILE a `[washout]` section
    /// (`hexacue ctl preset save`, `hexacue tune --out`); repeatable.
    #[arg(long = "preset", value_name = "NAME=FILE")]
    pub presets: Vec<String>,
    /// Write every figure as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Worker threads (default: the number of CPUs).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// A washout variant: a name and the whole config it runs with.
#[derive(Debug, Clone)]
pub struct Variant {
    /// `fixed`, `fuzzy`, a preset's name.
    pub name: String,
    /// The config.
    pub config: Config,
}

/// The hard constraints of a ride (the tuner's and the table's
/// "feasible"): no frame in which the washout's command broke a leg
/// length, rate or acceleration limit, no supervisor intervention, and a
/// peak leg use of at most [`MAX_LEG_USE`].
pub const MAX_LEG_USE: f64 = 0.9;

/// What one ride under one variant gave.
#[derive(Debug, Clone, PartialEq)]
pub struct RideResult {
    /// Cue scores.
    pub scores: CueScores,
    /// Frames run.
    pub frames: usize,
    /// Frames in which the washout's command broke a limit (before the
    /// supervisor).
    pub limit_frames: u64,
    /// Frames in which the supervisor's filter changed the command.
    pub interventions: u64,
    /// Per-frame washout compute time, ns (empty unless timed).
    pub washout_ns: Vec<u32>,
}

impl RideResult {
    /// Peak leg use, 0…1 (1 = at a limit).
    pub fn peak_leg_use(&self) -> f64 {
        self.scores.workspace_peak
    }

    /// All hard constraints hold.
    pub fn feasible(&self) -> bool {
        self.violation() == 0.0
    }

    /// How far the constraints are broken (0 = feasible): limit frames +
    /// interventions + 1000 per unit of leg use above [`MAX_LEG_USE`].
    pub fn violation(&self) -> f64 {
        let leg = (self.peak_leg_use() - MAX_LEG_USE).max(0.0);
        let leg = if leg.is_nan() { 1.0 } else { leg };
        (self.limit_frames + self.interventions) as f64 + 1000.0 * leg
    }
}

/// Run `scenario` (its own length) through the chain with `cfg`, ideal
/// drives; `time` measures the washout's compute time per frame.
pub fn run_ride(cfg: &Config, scenario: Scenario, time: bool) -> Result<RideResult> {
    let frames = frames_of(&scenario);
    let mut chain = Chain::new(cfg, scenario)?;
    if time {
        chain.time_washout(frames);
    }
    let mut summary = Summary::new(chain.platform(), cfg);
    let mut cols = CueColumns::with_capacity(frames);
    for _ in 0..frames {
        let r = chain.step();
        summary.add(&r);
        cols.push(&r);
    }
    summary.finish(chain.supervisor(), chain.motion_rejected());
    Ok(RideResult {
        scores: scores_of(&cols.into_table(), cfg)?,
        frames,
        limit_frames: summary.limits.any,
        interventions: summary.supervisor.interventions,
        washout_ns: chain.washout_ns().to_vec(),
    })
}

/// Worker threads to use: `requested`, else the CPUs available.
pub fn threads(requested: Option<usize>) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// `f` on every item, on `threads` scoped threads taking the next item as
/// they finish one (long and short rides balance); results in item order.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let mut out: Vec<(usize, R)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads.clamp(1, items.len().max(1)))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(i) else { break };
                        mine.push((i, f(item)));
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, r)| r).collect()
}

/// The variants of `args`: each mode, then each preset, over `cfg`.
pub fn variants(cfg: &Config, modes: &[String], presets: &[String]) -> Result<Vec<Variant>> {
    let mut out = Vec::new();
    for m in modes {
        let config = cfg
            .with_sets(&[format!("washout.mode=\"{m}\"")])
            .with_context(|| format!("--modes {m}"))?;
        out.push(Variant {
            name: m.clone(),
            config,
        });
    }
    for p in presets {
        let (name, file) = p
            .split_once('=')
            .filter(|(n, f)| !n.is_empty() && !f.is_empty())
            .ok_or_else(|| UsageError(format!("--preset {p}: expected NAME=FILE")))?;
        let text = std::fs::read_to_string(file)
            .map_err(|e| UsageError(format!("--preset {name}: reading {file}: {e}")))?;
        let config = cfg
            .with_section("washout", &text, file)
            .with_context(|| format!("--preset {name}={file}"))?;
        out.push(Variant {
            name: name.to_string(),
            config,
        });
    }
    let mut names: Vec<&str> = out.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(UsageError(format!(
            "variant `{}` named twice (--modes, --preset)",
            w[0]
        ))
        .into());
    }
    if out.is_empty() {
        return Err(UsageError("no variant to run: give --modes or --preset".into()).into());
    }
    Ok(out)
}

/// One channel's scores in the JSON: its name and the fields of its
/// [`ChannelScore`](hexacue_analysis::scores::ChannelScore), side by side.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ChannelRow {
    /// `f_x` … `w_yaw`.
    pub channel: &'static str,
    /// RMS and peak perceived error, correlation, delay, false cues.
    #[serde(flatten)]
    pub score: hexacue_analysis::scores::ChannelScore,
}

/// Washout compute time per frame, µs.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Timing {
    /// Frames measured.
    pub frames: usize,
    /// Mean, µs.
    pub mean_us: f64,
    /// Median, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// 99.9th percentile, µs.
    pub p999_us: f64,
    /// Largest, µs.
    pub max_us: f64,
}

impl Timing {
    /// Of `ns` (any order).
    pub fn of(ns: &[u32]) -> Timing {
        if ns.is_empty() {
            return Timing::default();
        }
        let mut v = ns.to_vec();
        v.sort_unstable();
        let q = |p: f64| {
            let i = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
            f64::from(v[i]) / 1000.0
        };
        Timing {
            frames: v.len(),
            mean_us: v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64 / 1000.0,
            p50_us: q(0.5),
            p99_us: q(0.99),
            p999_us: q(0.999),
            max_us: f64::from(v[v.len() - 1]) / 1000.0,
        }
    }
}

/// One ride under one variant, as the JSON has it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    /// Ride name.
    pub ride: String,
    /// `train` or `held`.
    pub split: Split,
    /// Variant name.
    pub variant: String,
    /// Frames run.
    pub frames: usize,
    /// 1 / Σ RMS.
    pub fitness: f64,
    /// Σ RMS of the six perceived errors.
    pub sum_rms: f64,
    /// Per channel.
    pub channels: Vec<ChannelRow>,
    /// All false-cue episodes.
    pub false_cues: usize,
    /// Peak leg use, 0…1.
    pub leg_use_peak: f64,
    /// RMS leg use, 0…1.
    pub leg_use_rms: f64,
    /// Frames in which the washout's command broke a limit.
    pub limit_frames: u64,
    /// Supervisor interventions.
    pub interventions: u64,
    /// 0 limit frames, 0 interventions, peak leg use ≤ 90 %.
    pub feasible: bool,
    /// Washout compute time per frame.
    pub washout_time: Timing,
}

/// Per variant, over the set.
#[derive(Debug, Clone, serde::Serialize)]
pub struct VariantSummary {
    /// Variant name.
    pub variant: String,
    /// Mean fitness on the training rides (`None` without any).
    pub train_mean_fitness: Option<f64>,
    /// Mean fitness on the held-out rides.
    pub held_mean_fitness: Option<f64>,
    /// Rides on which every constraint held, of all rides.
    pub feasible_rides: usize,
    /// Rides run.
    pub rides: usize,
    /// Highest peak leg use over the rides.
    pub leg_use_peak: f64,
    /// Washout compute time per frame over every frame of every ride.
    pub washout_time: Timing,
}

/// A ride of the set in the JSON.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RideInfo {
    /// Name.
    pub name: String,
    /// `train` or `held`.
    pub split: Split,
    /// What it is.
    pub description: String,
    /// Frames (50 Hz).
    pub frames: usize,
}

/// The whole benchmark.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// Ride-set name and version.
    pub ride_set: String,
    /// The rides run.
    pub rides: Vec<RideInfo>,
    /// Per variant.
    pub variants: Vec<VariantSummary>,
    /// Per ride and variant.
    pub rows: Vec<BenchRow>,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of all rides, s.
    pub wall_s: f64,
}

fn mean(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64)
}

/// Run `rides` under every variant on `threads` threads.
pub fn bench(
    set_name: &str,
    rides: &[Ride],
    variants: &[Variant],
    threads: usize,
) -> Result<BenchReport> {
    let mut jobs = Vec::new();
    let mut infos = Vec::new();
    for ride in rides {
        // The scenario of the first variant: the rides do not depend on
        // `[washout]`, only on `[sim]` and `[plausibility]`.
        let sc = ride.scenario(&variants[0].config)?;
        infos.push(RideInfo {
            name: ride.name.to_string(),
            split: ride.split,
            description: ride.description.to_string(),
            frames: frames_of(&sc),
        });
        for v in variants {
            jobs.push((ride, v, sc.clone()));
        }
    }
    let t0 = Instant::now();
    let results = parallel_map(&jobs, threads, |(ride, v, sc)| {
        run_ride(&v.config, sc.clone(), true)
            .with_context(|| format!("ride {} with {}", ride.name, v.name))
    });
    let wall_s = t0.elapsed().as_secs_f64();
    let mut rows = Vec::new();
    let mut times: Vec<(&str, Vec<u32>)> = Vec::new();
    for ((ride, v, _), r) in jobs.iter().zip(results) {
        let r = r?;
        let s = &r.scores;
        rows.push(BenchRow {
            ride: ride.name.to_string(),
            split: ride.split,
            variant: v.name.clone(),
            frames: r.frames,
            fitness: s.fitness,
            sum_rms: s.sum_rms,
            channels: CHANNELS
                .iter()
                .zip(&s.channels)
                .map(|(name, c)| ChannelRow {
                    channel: name,
                    score: *c,
                })
                .collect(),
            false_cues: s.false_cues(),
            leg_use_peak: s.workspace_peak,
            leg_use_rms: s.workspace_rms,
            limit_frames: r.limit_frames,
            interventions: r.interventions,
            feasible: r.feasible(),
            washout_time: Timing::of(&r.washout_ns),
        });
        // The raw times, for the variant's percentiles over all frames.
        times.push((v.name.as_str(), r.washout_ns));
    }
    let summaries = variants
        .iter()
        .map(|v| {
            let mine: Vec<&BenchRow> = rows.iter().filter(|r| r.variant == v.name).collect();
            let fit = |split| {
                mean(
                    &mine
                        .iter()
                        .filter(|r| r.split == split)
                        .map(|r| r.fitness)
                        .collect::<Vec<_>>(),
                )
            };
            let ns: Vec<u32> = times
                .iter()
                .filter(|(n, _)| *n == v.name)
                .flat_map(|(_, t)| t.iter().copied())
                .collect();
            VariantSummary {
                variant: v.name.clone(),
                train_mean_fitness: fit(Split::Train),
                held_mean_fitness: fit(Split::Held),
                feasible_rides: mine.iter().filter(|r| r.feasible).count(),
                rides: mine.len(),
                leg_use_peak: mine.iter().map(|r| r.leg_use_peak).fold(0.0, f64::max),
                washout_time: Timing::of(&ns),
            }
        })
        .collect();
    Ok(BenchReport {
        ride_set: set_name.to_string(),
        rides: infos,
        variants: summaries,
        rows,
        threads,
        wall_s,
    })
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

/// The report as Markdown: a summary per variant, then one row per ride
/// and variant.
pub fn markdown(r: &BenchReport) -> String {
    let mut s = format!(
        "Ride set `{}`: {} rides, {} variants, {} threads, {:.1} s wall.\n\n",
        r.ride_set,
        r.rides.len(),
        r.variants.len(),
        r.threads,
        r.wall_s
    );
    s.push_str("| variant | train mean fitness | held-out mean fitness | feasible rides | peak leg use | washout µs/frame mean / p99 / max |\n|---|---|---|---|---|---|\n");
    for v in &r.variants {
        let t = &v.washout_time;
        s.push_str(&format!(
            "| {} | {} | {} | {}/{} | {:.0} % | {:.2} / {:.2} / {:.1} |\n",
            v.variant,
            opt(v.train_mean_fitness, 3),
            opt(v.held_mean_fitness, 3),
            v.feasible_rides,
            v.rides,
            100.0 * v.leg_use_peak,
            t.mean_us,
            t.p99_us,
            t.max_us
        ));
    }
    s.push_str("\n| ride | split | variant | fitness | RMS f_x f_y f_z (m/s²) | RMS roll pitch yaw (deg/s) | peak f_x f_y f_z (m/s²) | peak roll pitch yaw (deg/s) | corr f_x f_y / roll yaw | delay f_x f_y (s) | false cues | peak / RMS leg use | limit frames | interventions | washout µs p50 / p99 |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for row in &r.rows {
        let c: Vec<_> = row.channels.iter().map(|c| c.score).collect();
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} {:.3} {:.3} | {:.2} {:.2} {:.2} | {:.3} {:.3} {:.3} | {:.2} {:.2} {:.2} | {} {} / {} {} | {} {} | {} | {:.0} % / {:.0} % | {} | {} | {:.2} / {:.2} |\n",
            row.ride,
            row.split.label(),
            row.variant,
            row.fitness,
            c[0].rms_error,
            c[1].rms_error,
            c[2].rms_error,
            c[3].rms_error.to_degrees(),
            c[4].rms_error.to_degrees(),
            c[5].rms_error.to_degrees(),
            c[0].peak_error,
            c[1].peak_error,
            c[2].peak_error,
            c[3].peak_error.to_degrees(),
            c[4].peak_error.to_degrees(),
            c[5].peak_error.to_degrees(),
            opt(c[0].correlation, 2),
            opt(c[1].correlation, 2),
            opt(c[3].correlation, 2),
            opt(c[5].correlation, 2),
            opt(c[0].delay_s, 2),
            opt(c[1].delay_s, 2),
            row.false_cues,
            100.0 * row.leg_use_peak,
            100.0 * row.leg_use_rms,
            row.limit_frames,
            row.interventions,
            row.washout_time.p50_us,
            row.washout_time.p99_us,
        ));
    }
    s
}

/// `hexacue bench cue`.
pub fn run(cfg: &Config, args: &CueBenchArgs) -> Result<i32> {
    let set = ride_set(&args.ride_set)?;
    let rides = select(set, &args.rides)?;
    let variants = variants(cfg, &args.modes, &args.presets)?;
    let report = bench(&args.ride_set, &rides, &variants, threads(args.threads))?;
    print!("{}", markdown(&report));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report).context("serializing the bench")?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(0)
}
