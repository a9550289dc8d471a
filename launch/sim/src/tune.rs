//! `hexacue tune`: the washout's parameters for the rig in the config,
//! found by a derivative-free search ([`crate::cmaes`]) on the training
//! rides of a ride set ([`crate::rides`]).
//!
//! - **Objective**: the mean fitness (1 / Σ RMS of the perceived error,
//!   [`hexacue_analysis::scores`]) over the training rides, each run
//!   through the whole chain (washout, workspace stage, supervisor) with
//!   the config's geometry and limits, on ideal drives.
//! - **Hard constraints** on every training ride: 0 limit frames (the
//!   washout's command within the leg length, rate and acceleration
//!   limits), 0 supervisor interventions, peak leg use ≤ 90 %. Candidates
//!   are ranked feasible first (by fitness), then infeasible (by how far
//!   they break the constraints, [`RideResult::violation`]), so a candidate
//!   that breaks one is below every feasible one; the result is the best
//!   feasible candidate evaluated (the start included), never an
//!   infeasible one.
//! - **Search space** ([`Space`]): positive parameters in log space
//!   between documented bounds, normalized to [0, 1]; a sample outside is
//!   evaluated at the nearest bound and ranked with a quadratic penalty on
//!   the distance (Hansen's tutorial, "boundaries and constraints").
//!   `--mode fixed`: the classical washout's translational cutoffs and
//!   scales, tilt cutoffs and rate limit, rotational cutoffs and scales
//!   (15). `--mode fuzzy`: the fuzzy tuner's output ranges (min and
//!   max/min per axis), the positions of its output sets, its input sets
//!   (DL, AL, LFSF) and the rotational scales, which it does not set (38).
//! - **Parallel**: each generation's candidates × rides run on every core
//!   ([`parallel_map`]).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context, Result};
use hexacue_common::config::washout::{WashoutConfig, WashoutMode};
use hexacue_common::config::Config;
use hexacue_common::UsageError;
use hexacue_input::Scenario;

use crate::bench_cue::{parallel_map, run_ride, threads, RideResult};
use crate::cmaes::Cmaes;
use crate::rides::{frames_of, ride_set, select, Ride, Split, CUE_SET_V1};

/// Which washout `hexacue tune` tunes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TuneMode {
    /// The classical washout's cutoffs, scales and tilt-rate limit.
    Fixed,
    /// The fuzzy tuner's sets and output ranges (and the rotational scales).
    Fuzzy,
}

/// `hexacue tune`.
#[derive(Debug, Clone, clap::Args)]
pub struct TuneArgs {
    /// What to tune.
    #[arg(long, value_enum)]
    pub mode: TuneMode,
    /// The ride set (its training rides are maximized, its held-out rides
    /// reported).
    #[arg(long, default_value = CUE_SET_V1, value_name = "NAME")]
    pub ride_set: String,
    /// Only these rides of the set (comma-separated; default all).
    #[arg(long, value_delimiter = ',', value_name = "RIDE,...")]
    pub rides: Vec<String>,
    /// Candidates to evaluate (each on every training ride), or
    /// generations with a `g` suffix (`40g`).
    #[arg(long, default_value = "400", value_name = "N|Ng")]
    pub budget: String,
    /// Stop after this many seconds of search (whatever the budget says).
    #[arg(long, value_name = "S")]
    pub max_seconds: Option<f64>,
    /// Seed of the search (the same seed, config and rides give the same
    /// preset).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Candidates a generation (default 4 + ⌊3 ln n⌋ for n parameters).
    #[arg(long, value_name = "N")]
    pub population: Option<usize>,
    /// Initial step size in the normalized [0, 1] coordinates.
    #[arg(long, default_value_t = 0.15, value_name = "S")]
    pub sigma: f64,
    /// Write the preset (a `[washout]` section) here; default stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the number of CPUs).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// How long the search runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// Candidate evaluations (rounded up to whole generations).
    Evaluations(usize),
    /// Generations.
    Generations(usize),
}

impl Budget {
    /// `N` or `Ng`.
    pub fn parse(s: &str) -> Result<Budget> {
        let bad = || {
            UsageError(format!("--budget {s}: expected a whole number of evaluations (400) or of generations with a g suffix (40g), at least 1"))
        };
        let (num, gens) = match s.strip_suffix('g') {
            Some(n) => (n, true),
            None => (s, false),
        };
        let n: usize = num.parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(bad().into());
        }
        Ok(if gens {
            Budget::Generations(n)
        } else {
            Budget::Evaluations(n)
        })
    }
}

/// One parameter of the search space: a name and its bounds (positive;
/// searched in log space).
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// What it is (a config key, or how it maps onto one).
    pub name: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// The search space of a mode: parameters, and the maps between a value
/// vector and the `[washout]` section.
#[derive(Debug, Clone)]
pub struct Space {
    mode: TuneMode,
    /// The parameters, in vector order.
    pub params: Vec<Param>,
}

fn p(name: impl Into<String>, lo: f64, hi: f64) -> Param {
    Param {
        name: name.into(),
        lo,
        hi,
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];
const RPY: [&str; 3] = ["roll", "pitch", "yaw"];

/// Bounds of `--mode fixed` (the translational and tilt cutoffs span the
/// published classical sets, 0.5–10 rad/s, with room either side; scales up
/// to 1.5 where the config allows 2; the tilt-rate limit the paper's 1–5
/// deg/s widened to 0.5–10).
const FIXED_BOUNDS: [(f64, f64); 6] = [
    (0.5, 15.0), // translational.omega_rad_s
    (0.05, 1.5), // translational.scale
    (0.5, 20.0), // tilt.omega_rad_s
    (0.5, 10.0), // tilt.rate_limit_deg_s
    (0.1, 10.0), // rotational.omega_rad_s
    (0.02, 1.5), // rotational.scale
];

/// Bounds of an output range's minimum and of its max/min ratio in `--mode
/// fuzzy`: (name, min lo, min hi, ratio hi, ceiling of max).
const FUZZY_RANGES: [(&str, usize, f64, f64, f64, f64); 5] = [
    ("w_hpf_d_rad_s", 3, 0.3, 15.0, 20.0, 50.0),
    ("w_lpf_d_rad_s", 2, 0.5, 15.0, 20.0, 50.0),
    ("w_hpf_theta_rad_s", 3, 0.1, 8.0, 20.0, 50.0),
    ("k", 3, 0.05, 1.0, 10.0, 2.0),
    ("tilt_rate_limit_deg_s", 1, 0.5, 8.0, 5.0, 90.0),
];
/// Smallest max/min ratio of a fuzzy output range.
const RATIO_MIN: f64 = 1.05;
/// Bounds of a set-spacing exponent γ.
const GAMMA: (f64, f64) = (0.3, 3.0);

/// Set positions `(i/4)^γ`, i = 0…4: 0 … 1, strictly increasing.
fn powers(gamma: f64) -> [f64; 5] {
    std::array::from_fn(|i| (i as f64 / 4.0).powf(gamma))
}

/// The γ that best fits increasing positions `f` (0 … 1) as `(i/4)^γ`.
fn fit_gamma(f: &[f64; 5]) -> f64 {
    let (lo, hi) = (f[0], f[4]);
    let span = hi - lo;
    if span <= 0.0 {
        return 1.0;
    }
    let g: Vec<f64> = (1..4)
        .filter_map(|i| {
            let y = (f[i] - lo) / span;
            (y > 0.0 && y < 1.0).then(|| y.ln() / (i as f64 / 4.0).ln())
        })
        .collect();
    if g.is_empty() {
        1.0
    } else {
        g.iter().sum::<f64>() / g.len() as f64
    }
}

impl Space {
    /// The space of `mode`.
    pub fn new(mode: TuneMode) -> Space {
        let mut params = Vec::new();
        match mode {
            TuneMode::Fixed => {
                let b = FIXED_BOUNDS;
                for a in XYZ {
                    params.push(p(format!("translational.omega_rad_s.{a}"), b[0].0, b[0].1));
                }
                for a in XYZ {
                    params.push(p(format!("translational.scale.{a}"), b[1].0, b[1].1));
                }
                for a in ["x", "y"] {
                    params.push(p(format!("tilt.omega_rad_s.{a}"), b[2].0, b[2].1));
                }
                params.push(p("tilt.rate_limit_deg_s", b[3].0, b[3].1));
                for a in RPY {
                    params.push(p(format!("rotational.omega_rad_s.{a}"), b[4].0, b[4].1));
                }
                for a in RPY {
                    params.push(p(format!("rotational.scale.{a}"), b[5].0, b[5].1));
                }
            }
            TuneMode::Fuzzy => {
                for (name, axes, lo, hi, ratio, _) in FUZZY_RANGES {
                    for i in 0..axes {
                        params.push(p(format!("fuzzy.outputs.{name}.min[{i}]"), lo, hi));
                    }
                    for i in 0..axes {
                        params.push(p(
                            format!("fuzzy.outputs.{name}.max[{i}]/min[{i}]"),
                            RATIO_MIN,
                            ratio,
                        ));
                    }
                }
                for (name, _, _, _, _, _) in FUZZY_RANGES {
                    params.push(p(
                        format!("fuzzy.outputs.{name}.set_fractions = (i/4)^γ: γ"),
                        GAMMA.0,
                        GAMMA.1,
                    ));
                }
                params.push(p("fuzzy.dl_centres: VN", 0.02, 0.5));
                params.push(p(
                    "fuzzy.dl_centres = 1 − (1 − VN)(i/4)^γ: γ",
                    GAMMA.0,
                    GAMMA.1,
                ));
                params.push(p("fuzzy.al_centres: VN", 0.02, 0.5));
                params.push(p(
                    "fuzzy.al_centres = 1 − (1 − VN)(i/4)^γ: γ",
                    GAMMA.0,
                    GAMMA.1,
                ));
                params.push(p("fuzzy.lfsf_centres_mps2: VB", 1.0, 15.0));
                params.push(p(
                    "fuzzy.lfsf_centres_mps2 = VB (i/4)^γ: γ",
                    GAMMA.0,
                    GAMMA.1,
                ));
                for a in RPY {
                    params.push(p(format!("rotational.scale.{a}"), 0.02, 1.5));
                }
            }
        }
        Space { mode, params }
    }

    /// Parameters.
    pub fn dim(&self) -> usize {
        self.params.len()
    }

    /// The values of `w` in this space (those outside the bounds or not of
    /// the space's form are fitted; [`Space::normalize`] clamps them).
    pub fn values_of(&self, w: &WashoutConfig) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.dim());
        match self.mode {
            TuneMode::Fixed => {
                v.extend(w.translational.omega_rad_s);
                v.extend(w.translational.scale);
                v.extend(w.tilt.omega_rad_s);
                v.push(w.tilt.rate_limit_deg_s);
                v.extend(w.rotational.omega_rad_s);
                v.extend(w.rotational.scale);
            }
            TuneMode::Fuzzy => {
                let o = &w.fuzzy.outputs;
                let ranges: [(Vec<f64>, Vec<f64>, [f64; 5]); 5] = [
                    (
                        o.w_hpf_d_rad_s.min.to_vec(),
                        o.w_hpf_d_rad_s.max.to_vec(),
                        o.w_hpf_d_rad_s.set_fractions,
                    ),
                    (
                        o.w_lpf_d_rad_s.min.to_vec(),
                        o.w_lpf_d_rad_s.max.to_vec(),
                        o.w_lpf_d_rad_s.set_fractions,
                    ),
                    (
                        o.w_hpf_theta_rad_s.min.to_vec(),
                        o.w_hpf_theta_rad_s.max.to_vec(),
                        o.w_hpf_theta_rad_s.set_fractions,
                    ),
                    (o.k.min.to_vec(), o.k.max.to_vec(), o.k.set_fractions),
                    (
                        vec![o.tilt_rate_limit_deg_s.min],
                        vec![o.tilt_rate_limit_deg_s.max],
                        o.tilt_rate_limit_deg_s.set_fractions,
                    ),
                ];
                for (min, max, _) in &ranges {
                    v.extend(min);
                    v.extend(min.iter().zip(max).map(|(a, b)| b / a));
                }
                for (_, _, f) in &ranges {
                    v.push(fit_gamma(f));
                }
                let f = &w.fuzzy;
                let dl = f.dl_centres;
                v.push(dl[4]);
                v.push(fit_gamma(&dl.map(|c| 1.0 - c)));
                let al = f.al_centres;
                v.push(al[4]);
                v.push(fit_gamma(&al.map(|c| 1.0 - c)));
                let l = f.lfsf_centres_mps2;
                v.push(l[4]);
                v.push(fit_gamma(&l));
                v.extend(w.rotational.scale);
            }
        }
        v
    }

    /// `base` with the values `v` (each within its bounds) set; the mode
    /// set to the space's.
    pub fn apply(&self, base: &WashoutConfig, v: &[f64]) -> WashoutConfig {
        let mut w = base.clone();
        let mut it = v.iter().copied();
        let mut next = || it.next().unwrap_or(1.0);
        match self.mode {
            TuneMode::Fixed => {
                w.mode = WashoutMode::Fixed;
                w.translational.omega_rad_s = std::array::from_fn(|_| next());
                w.translational.scale = std::array::from_fn(|_| next());
                w.tilt.omega_rad_s = std::array::from_fn(|_| next());
                w.tilt.rate_limit_deg_s = next();
                w.rotational.omega_rad_s = std::array::from_fn(|_| next());
                w.rotational.scale = std::array::from_fn(|_| next());
            }
            TuneMode::Fuzzy => {
                w.mode = WashoutMode::Fuzzy;
                let mut ranges: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
                for (_, axes, _, _, _, ceiling) in FUZZY_RANGES {
                    let min: Vec<f64> = (0..axes).map(|_| next()).collect();
                    let max: Vec<f64> = min.iter().map(|m| (m * next()).min(ceiling)).collect();
                    ranges.push((min, max));
                }
                let fr: Vec<[f64; 5]> = (0..5).map(|_| powers(next())).collect();
                let o = &mut w.fuzzy.outputs;
                let a3 = |v: &[f64]| -> [f64; 3] { std::array::from_fn(|i| v[i]) };
                let a2 = |v: &[f64]| -> [f64; 2] { std::array::from_fn(|i| v[i]) };
                o.w_hpf_d_rad_s.min = a3(&ranges[0].0);
                o.w_hpf_d_rad_s.max = a3(&ranges[0].1);
                o.w_hpf_d_rad_s.set_fractions = fr[0];
                o.w_lpf_d_rad_s.min = a2(&ranges[1].0);
                o.w_lpf_d_rad_s.max = a2(&ranges[1].1);
                o.w_lpf_d_rad_s.set_fractions = fr[1];
                o.w_hpf_theta_rad_s.min = a3(&ranges[2].0);
                o.w_hpf_theta_rad_s.max = a3(&ranges[2].1);
                o.w_hpf_theta_rad_s.set_fractions = fr[2];
                o.k.min = a3(&ranges[3].0);
                o.k.max = a3(&ranges[3].1);
                o.k.set_fractions = fr[3];
                o.tilt_rate_limit_deg_s.min = ranges[4].0[0];
                o.tilt_rate_limit_deg_s.max = ranges[4].1[0];
                o.tilt_rate_limit_deg_s.set_fractions = fr[4];
                let margin = |vn: f64, g: f64| powers(g).map(|x| 1.0 - (1.0 - vn) * x);
                let (vn, g) = (next(), next());
                w.fuzzy.dl_centres = margin(vn, g);
                let (vn, g) = (next(), next());
                w.fuzzy.al_centres = margin(vn, g);
                let (vb, g) = (next(), next());
                w.fuzzy.lfsf_centres_mps2 = powers(g).map(|x| vb * x);
                w.rotational.scale = std::array::from_fn(|_| next());
            }
        }
        w
    }

    /// Values → normalized coordinates (log scale, 0 at `lo`, 1 at `hi`),
    /// clamped to [0, 1].
    pub fn normalize(&self, v: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(v)
            .map(|(p, x)| {
                ((x.max(1e-12).ln() - p.lo.ln()) / (p.hi.ln() - p.lo.ln())).clamp(0.0, 1.0)
            })
            .collect()
    }

    /// Normalized coordinates → values (clamped to the bounds first) and
    /// the squared distance by which `u` lay outside [0, 1].
    pub fn denormalize(&self, u: &[f64]) -> (Vec<f64>, f64) {
        let mut outside = 0.0;
        let v = self
            .params
            .iter()
            .zip(u)
            .map(|(p, &x)| {
                let c = x.clamp(0.0, 1.0);
                outside += (x - c) * (x - c);
                (p.lo.ln() + c * (p.hi.ln() - p.lo.ln())).exp()
            })
            .collect();
        (v, outside)
    }
}

/// A candidate evaluated on the training rides.
#[derive(Debug, Clone)]
pub struct Evaluated {
    /// Its config.
    pub config: Config,
    /// Per training ride (an error: the config did not build).
    pub rides: Vec<RideResult>,
    /// Mean fitness over the rides.
    pub fitness: f64,
    /// Sum of the rides' constraint violations (0 = feasible).
    pub violation: f64,
    /// Squared distance outside the bounds (0 for a point inside).
    pub outside: f64,
}

impl Evaluated {
    /// Every constraint holds on every ride.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Total order, best first: feasible before infeasible; feasible by
    /// fitness less the bound penalty, infeasible by violation plus it.
    fn better(&self, other: &Evaluated) -> std::cmp::Ordering {
        use std::cmp::Ordering;
        match (self.feasible(), other.feasible()) {
            (true, false) => Ordering::Less,
            (false, true) => Ordering::Greater,
            (true, true) => {
                let a = self.fitness - PENALTY * self.outside;
                let b = other.fitness - PENALTY * other.outside;
                b.total_cmp(&a)
            }
            (false, false) => {
                let a = self.violation + PENALTY * self.outside;
                let b = other.violation + PENALTY * other.outside;
                a.total_cmp(&b)
            }
        }
    }
}

/// Weight of the squared distance outside the bounds in the ranking.
const PENALTY: f64 = 10.0;

/// Evaluate configs on rides (their scenarios prepared once), every
/// config × ride on `threads` threads.
pub fn evaluate(
    configs: &[Config],
    scenarios: &[Scenario],
    threads: usize,
) -> Vec<(Vec<RideResult>, f64, f64)> {
    // Longest rides first, so the last jobs of a batch are short.
    let mut order: Vec<usize> = (0..scenarios.len()).collect();
    order.sort_by_key(|&r| std::cmp::Reverse(frames_of(&scenarios[r])));
    let jobs: Vec<(usize, usize)> = order
        .iter()
        .flat_map(|&r| (0..configs.len()).map(move |c| (c, r)))
        .collect();
    let results = parallel_map(&jobs, threads, |&(c, r)| {
        run_ride(&configs[c], scenarios[r].clone(), false)
    });
    let mut per: Vec<Vec<Option<RideResult>>> = vec![vec![None; scenarios.len()]; configs.len()];
    let mut failed = vec![false; configs.len()];
    for (&(c, r), res) in jobs.iter().zip(results) {
        match res {
            Ok(x) => per[c][r] = Some(x),
            Err(_) => failed[c] = true,
        }
    }
    per.into_iter()
        .zip(failed)
        .map(|(rides, failed)| {
            let rides: Vec<RideResult> = rides.into_iter().flatten().collect();
            if failed || rides.is_empty() {
                return (rides, 0.0, f64::MAX);
            }
            let fitness = rides.iter().map(|r| r.scores.fitness).sum::<f64>() / rides.len() as f64;
            let violation = rides.iter().map(RideResult::violation).sum();
            (rides, fitness, violation)
        })
        .collect()
}

/// Options of a search.
#[derive(Debug, Clone)]
pub struct TuneOptions {
    /// What to tune.
    pub mode: TuneMode,
    /// How long.
    pub budget: Budget,
    /// Wall-time cap, s.
    pub max_seconds: Option<f64>,
    /// Seed.
    pub seed: u64,
    /// Candidates a generation.
    pub population: Option<usize>,
    /// Initial step, normalized coordinates.
    pub sigma: f64,
    /// Worker threads.
    pub threads: usize,
}

/// The figures of one generation (the progress line).
#[derive(Debug, Clone, Copy)]
pub struct Generation {
    /// Generation number, from 1.
    pub generation: usize,
    /// Best training fitness of the generation's feasible candidates.
    pub best: Option<f64>,
    /// Mean training fitness of all its candidates.
    pub mean: f64,
    /// Feasible candidates.
    pub feasible: usize,
    /// Candidates.
    pub candidates: usize,
    /// Best feasible training fitness so far.
    pub best_so_far: Option<f64>,
    /// Step size.
    pub sigma: f64,
    /// Rides evaluated per second, this generation.
    pub rides_per_s: f64,
}

impl std::fmt::Display for Generation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let o = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.4}"));
        write!(
            f,
            "gen {:>4}: best {} mean {:.4} feasible {:>2}/{} | best so far {} | σ {:.4} | {:.1} rides/s",
            self.generation,
            o(self.best),
            self.mean,
            self.feasible,
            self.candidates,
            o(self.best_so_far),
            self.sigma,
            self.rides_per_s
        )
    }
}

/// What a search found.
#[derive(Debug, Clone)]
pub struct TuneOutcome {
    /// The start (the base config in the mode tuned), evaluated.
    pub start: Evaluated,
    /// The best feasible candidate (the start included), `None` if none.
    pub best: Option<Evaluated>,
    /// Generations run.
    pub generations: usize,
    /// Candidates evaluated (the start included).
    pub evaluations: usize,
    /// Ride runs.
    pub rides_evaluated: usize,
    /// Wall time of the search, s.
    pub wall_s: f64,
}

impl TuneOutcome {
    /// Rides evaluated per second over the search.
    pub fn rides_per_s(&self) -> f64 {
        self.rides_evaluated as f64 / self.wall_s.max(1e-9)
    }
}

/// Search from `base` (its `[washout]` in `opts.mode`) on `train`;
/// `progress` gets each generation.
pub fn tune(
    base: &Config,
    train: &[Scenario],
    opts: &TuneOptions,
    mut progress: impl FnMut(&Generation),
) -> Result<TuneOutcome> {
    if train.is_empty() {
        return Err(UsageError(
            "no training rides to tune on (--rides names only held-out rides?)".into(),
        )
        .into());
    }
    let space = Space::new(opts.mode);
    let mode = match opts.mode {
        TuneMode::Fixed => WashoutMode::Fixed,
        TuneMode::Fuzzy => WashoutMode::Fuzzy,
    };
    let mut start_cfg = base.clone();
    start_cfg.washout.mode = mode;
    start_cfg
        .validate()
        .context("the start config in the mode tuned")?;
    let t0 = Instant::now();
    let mut rides_evaluated = train.len();
    let (rides, fitness, violation) =
        evaluate(std::slice::from_ref(&start_cfg), train, opts.threads)
            .pop()
            .ok_or_else(|| anyhow!("no result for the start"))?;
    let start = Evaluated {
        config: start_cfg.clone(),
        rides,
        fitness,
        violation,
        outside: 0.0,
    };
    let mut best = start.feasible().then(|| start.clone());
    let u0 = space.normalize(&space.values_of(&start_cfg.washout));
    let mut es = Cmaes::new(&u0, opts.sigma, opts.population, opts.seed);
    let lambda = es.lambda();
    let generations = match opts.budget {
        Budget::Generations(g) => g,
        Budget::Evaluations(n) => n.div_ceil(lambda),
    };
    let mut evaluations = 1;
    let mut done = 0;
    for g in 1..=generations {
        if opts
            .max_seconds
            .is_some_and(|s| t0.elapsed().as_secs_f64() >= s)
        {
            break;
        }
        let tg = Instant::now();
        let us = es.ask();
        let mut outside = Vec::with_capacity(lambda);
        let configs: Vec<Config> = us
            .iter()
            .map(|u| {
                let (v, out) = space.denormalize(u);
                outside.push(out);
                let mut c = base.clone();
                c.washout = space.apply(&base.washout, &v);
                c
            })
            .collect();
        let valid: Vec<bool> = configs.iter().map(|c| c.validate().is_ok()).collect();
        let results = evaluate(&configs, train, opts.threads);
        rides_evaluated += lambda * train.len();
        evaluations += lambda;
        let cands: Vec<Evaluated> = configs
            .into_iter()
            .zip(results)
            .zip(outside)
            .zip(valid)
            .map(
                |(((config, (rides, fitness, violation)), outside), ok)| Evaluated {
                    config,
                    rides,
                    fitness,
                    violation: if ok { violation } else { f64::MAX },
                    outside,
                },
            )
            .collect();
        let mut order: Vec<usize> = (0..cands.len()).collect();
        order.sort_by(|&a, &b| cands[a].better(&cands[b]));
        es.tell(&order);
        let feasible: Vec<&Evaluated> = cands.iter().filter(|c| c.feasible()).collect();
        // The best feasible candidate by its own fitness (a point evaluated
        // at the bound is that bound's config: no penalty here).
        if let Some(top) = feasible
            .iter()
            .max_by(|a, b| a.fitness.total_cmp(&b.fitness))
        {
            if best.as_ref().is_none_or(|b| top.fitness > b.fitness) {
                best = Some((*top).clone());
            }
        }
        done = g;
        progress(&Generation {
            generation: g,
            best: feasible.iter().map(|c| c.fitness).reduce(f64::max),
            mean: cands.iter().map(|c| c.fitness).sum::<f64>() / cands.len() as f64,
            feasible: feasible.len(),
            candidates: cands.len(),
            best_so_far: best.as_ref().map(|b| b.fitness),
            sigma: es.sigma(),
            rides_per_s: (lambda * train.len()) as f64 / tg.elapsed().as_secs_f64().max(1e-9),
        });
        if es.sigma() < 1e-6 {
            break;
        }
    }
    Ok(TuneOutcome {
        start,
        best,
        generations: done,
        evaluations,
        rides_evaluated,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The preset file of `cfg`: a comment, then its `[washout]` section
/// (what `hexacue ctl preset save` writes).
pub fn preset_text(cfg: &Config, comment: &str) -> Result<String> {
    let body = cfg.section_toml("washout")?;
    let mut s = String::new();
    for line in comment.lines() {
        s.push_str("# ");
        s.push_str(line);
        s.push('\n');
    }
    s.push_str(&body);
    Ok(s)
}

fn mean_fitness(r: &[RideResult]) -> Option<f64> {
    (!r.is_empty()).then(|| r.iter().map(|x| x.scores.fitness).sum::<f64>() / r.len() as f64)
}

/// `hexacue tune`.
pub fn run(cfg: &Config, args: &TuneArgs) -> Result<i32> {
    let budget = Budget::parse(&args.budget)?;
    if !(args.sigma > 0.0 && args.sigma <= 1.0) {
        return Err(UsageError(format!("--sigma {}: allowed (0, 1]", args.sigma)).into());
    }
    if args.population.is_some_and(|p| p < 4) {
        return Err(UsageError("--population: at least 4".into()).into());
    }
    let set = ride_set(&args.ride_set)?;
    let rides = select(set, &args.rides)?;
    let split = |s: Split| -> Result<(Vec<Ride>, Vec<Scenario>)> {
        let r: Vec<Ride> = rides.iter().filter(|r| r.split == s).copied().collect();
        let sc = r.iter().map(|r| r.scenario(cfg)).collect::<Result<_>>()?;
        Ok((r, sc))
    };
    let (train_rides, train) = split(Split::Train)?;
    let (held_rides, held) = split(Split::Held)?;
    let opts = TuneOptions {
        mode: args.mode,
        budget,
        max_seconds: args.max_seconds,
        seed: args.seed,
        population: args.population,
        sigma: args.sigma,
        threads: threads(args.threads),
    };
    let space = Space::new(args.mode);
    eprintln!(
        "tuning {:?} washout: {} parameters, {} training rides ({}), {} held-out, {} threads, seed {}",
        args.mode,
        space.dim(),
        train_rides.len(),
        train_rides.iter().map(|r| r.name).collect::<Vec<_>>().join(", "),
        held_rides.len(),
        opts.threads,
        opts.seed
    );
    let out = tune(cfg, &train, &opts, |g| eprintln!("{g}"))?;
    eprintln!(
        "{} generations, {} candidates, {} rides in {:.1} s: {:.1} rides/s",
        out.generations,
        out.evaluations,
        out.rides_evaluated,
        out.wall_s,
        out.rides_per_s()
    );
    let Some(best) = &out.best else {
        eprintln!(
            "no feasible candidate: every one broke a constraint on a training ride (0 limit frames, 0 supervisor interventions, peak leg use ≤ {:.0} %); the start's violation {:.1}. No preset written.",
            100.0 * crate::bench_cue::MAX_LEG_USE,
            out.start.violation
        );
        return Ok(1);
    };
    let held_of = |c: &Config| -> Vec<RideResult> {
        evaluate(std::slice::from_ref(c), &held, opts.threads)
            .pop()
            .map(|x| x.0)
            .unwrap_or_default()
    };
    let (start_held, best_held) = (held_of(&out.start.config), held_of(&best.config));
    let o = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.4}"));
    println!(
        "| ride | split | start fitness | tuned fitness | tuned peak leg use | tuned limit frames / interventions |\n|---|---|---|---|---|---|"
    );
    let rows = train_rides
        .iter()
        .zip(out.start.rides.iter().zip(&best.rides))
        .chain(held_rides.iter().zip(start_held.iter().zip(&best_held)));
    for (ride, (s, b)) in rows {
        println!(
            "| {} | {} | {:.4} | {:.4} | {:.0} % | {} / {} |",
            ride.name,
            ride.split.label(),
            s.scores.fitness,
            b.scores.fitness,
            100.0 * b.peak_leg_use(),
            b.limit_frames,
            b.interventions
        );
    }
    let held_feasible = best_held.iter().filter(|r| r.feasible()).count();
    println!(
        "\nmean fitness: training {:.4} → {:.4} ({}), held-out {} → {} (tuned feasible on {}/{} held-out rides); {:.1} rides/s",
        out.start.fitness,
        best.fitness,
        if out.start.feasible() { "start feasible" } else { "start infeasible" },
        o(mean_fitness(&start_held)),
        o(mean_fitness(&best_held)),
        held_feasible,
        best_held.len(),
        out.rides_per_s()
    );
    let comment = format!(
        "hexacue washout preset written by `hexacue tune --mode {mode} --ride-set {set} --budget {budget}{cap}{pop} --seed {seed}`\n\
         (hexacue ctl preset load NAME; also a --config file). Training mean fitness {:.4} (start {:.4}),\n\
         held-out {}; {} generations, {} candidates.",
        best.fitness,
        out.start.fitness,
        o(mean_fitness(&best_held)),
        out.generations,
        out.evaluations,
        mode = match args.mode {
            TuneMode::Fixed => "fixed",
            TuneMode::Fuzzy => "fuzzy",
        },
        set = args.ride_set,
        budget = args.budget,
        cap = args
            .max_seconds
            .map_or(String::new(), |s| format!(" --max-seconds {s}")),
        pop = args
            .population
            .map_or(String::new(), |p| format!(" --population {p}")),
        seed = args.seed,
    );
    let text = preset_text(&best.config, &comment)?;
    match &args.out {
        Some(path) => {
            std::fs::write(path, &text).with_context(|| format!("writing {}", path.display()))?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(0)
}
