//! Model-predictive motion cueing (`washout.mode = "mpc"`,
//! `[washout.mpc]`; docs/washout.md, "Model-predictive mode").
//!
//! Every frame a condensed quadratic program is solved over a horizon of
//! `blocks × block_frames` frames (move blocking: one platform
//! acceleration per degree of freedom and block), and the first block's
//! acceleration drives the platform for one frame:
//!
//! - **prediction model**: each degree of freedom a double integrator
//!   (exact for an acceleration held over the frame); the felt specific
//!   force `a + T·(roll, pitch)` with the tilt gains `T` of gravity seen in
//!   the tilted platform frame (`T ≈ [[0, −g], [g, 0]]`, from the pose's
//!   rotation at neutral); the felt angular rate the Euler-angle rate; the
//!   vehicle input held constant over the horizon;
//! - **perception**: the error felt − vehicle of each channel through the
//!   otolith (specific force) and canal (rates) models of
//!   [`hexacue_analysis::vestibular`] as sums of first-order lags (zero-order
//!   hold), the same models the cue scores use;
//! - **cost**: mean over the horizon of the weighted squared perceived
//!   error, plus position and velocity terms pulling each degree of freedom
//!   back to neutral (the washout), the acceleration and its change;
//! - **constraints**: per leg and block end, the leg length and rate
//!   linearized about the present pose through the inverse-kinematics
//!   Jacobian, and a braking margin (length plus `v·V/(2A)`, the distance a
//!   stop at `A` from `|v| ≤ V` at most needs); per block the leg
//!   acceleration and its change (jerk) — all within
//!   `limit_fraction` of the workspace stage's limits;
//! - **solver**: [`crate::qp::Admm`], warm-started from the last solution.
//!
//! The constraint matrix is `G ⊗ J` (`G` the per-leg rows over the blocks,
//! constant; `J` the 6×6 Jacobian of the present pose), so its products and
//! its Gram matrix `(GᵀG) ⊗ (JᵀJ)` cost little; the Hessian is constant.

use std::time::{Duration, Instant};

use hexacue_analysis::vestibular::{Canal, LagSum, Otolith};
use hexacue_common::config::mpc::MpcConfig;
use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;

use crate::qp::{Admm, Constraints, QpFailure, Settings};

/// Degrees of freedom (x, y, z, roll, pitch, yaw) and legs.
const ND: usize = 6;
/// Outputs per predicted frame: perceived error (6), position (6), velocity (6).
const NY: usize = 18;
/// Row types per leg: length, rate, acceleration, jerk, braking.
const ROW_TYPES: usize = 5;
/// Most blocks (the config allows 20).
const MAX_BLOCKS: usize = 20;
/// Solve-time histogram: bins of 10 µs up to 20 ms.
const HIST_BIN_NS: u64 = 10_000;
const HIST_BINS: usize = 2000;

/// Counters and solve times of the model-predictive mode.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcStats {
    /// Frames solved (or attempted).
    pub solves: u64,
    /// Frames that got the classical output (failed, not converged, over the
    /// budget, non-finite, or injected).
    pub fallbacks: u64,
    /// ADMM iterations of the last solve.
    pub last_iterations: u32,
    /// Solves accepted at the iteration limit with a small primal residual
    /// (not to full accuracy).
    pub inaccurate: u64,
    /// Solve time of the last frame, s.
    pub last_solve_s: f64,
    /// Longest solve time, s.
    pub max_solve_s: f64,
    hist: Vec<u32>,
}

impl MpcStats {
    fn new() -> MpcStats {
        MpcStats {
            solves: 0,
            fallbacks: 0,
            last_iterations: 0,
            inaccurate: 0,
            last_solve_s: 0.0,
            max_solve_s: 0.0,
            hist: vec![0; HIST_BINS + 1],
        }
    }

    fn record(&mut self, dt: Duration) {
        let s = dt.as_secs_f64();
        self.last_solve_s = s;
        self.max_solve_s = self.max_solve_s.max(s);
        let bin = ((dt.as_nanos() as u64) / HIST_BIN_NS).min(HIST_BINS as u64) as usize;
        self.hist[bin] += 1;
    }

    /// Solve-time percentile `p` in (0, 100], s (upper edge of its 10 µs
    /// bin; 20 ms for a solve longer than that); 0 before any solve.
    pub fn percentile_s(&self, p: f64) -> f64 {
        let total: u64 = self.hist.iter().map(|&c| u64::from(c)).sum();
        if total == 0 {
            return 0.0;
        }
        let want = ((p / 100.0) * total as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (i, &c) in self.hist.iter().enumerate() {
            seen += u64::from(c);
            if seen >= want {
                return (i as u64 + 1) as f64 * HIST_BIN_NS as f64 * 1e-9;
            }
        }
        HIST_BINS as f64 * HIST_BIN_NS as f64 * 1e-9
    }
}

/// One first-order lag of a channel's perception model.
#[derive(Debug, Clone, Copy)]
struct Lag {
    channel: usize,
    /// `s ← a·s + b·e`.
    a: f64,
    b: f64,
}

/// The constraint matrix `G ⊗ J`: row `r·6 + i` (per-leg row `r`, leg `i`),
/// column `b·6 + d` (block `b`, degree of freedom `d`).
#[derive(Debug, Clone)]
struct Kron {
    nb: usize,
    /// Per-leg rows, `(ROW_TYPES·nb) × nb`, row-major, scaled.
    g: Vec<f64>,
    /// `GᵀG`, `nb × nb`.
    gram: Vec<f64>,
    j: [[f64; ND]; ND],
    jtj: [[f64; ND]; ND],
}

impl Kron {
    fn per_leg_rows(&self) -> usize {
        ROW_TYPES * self.nb
    }
}

impl Constraints for Kron {
    fn rows(&self) -> usize {
        self.per_leg_rows() * ND
    }
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        let nb = self.nb;
        let mut jx = [[0.0; MAX_BLOCKS]; ND];
        for b in 0..nb {
            for i in 0..ND {
                let mut s = 0.0;
                for d in 0..ND {
                    s += self.j[i][d] * x[b * ND + d];
                }
                jx[i][b] = s;
            }
        }
        for r in 0..self.per_leg_rows() {
            let g = &self.g[r * nb..(r + 1) * nb];
            for i in 0..ND {
                let mut s = 0.0;
                for b in 0..nb {
                    s += g[b] * jx[i][b];
                }
                out[r * ND + i] = s;
            }
        }
    }
    fn mul_t(&self, y: &[f64], out: &mut [f64]) {
        let nb = self.nb;
        let mut yg = [[0.0; MAX_BLOCKS]; ND];
        for r in 0..self.per_leg_rows() {
            let g = &self.g[r * nb..(r + 1) * nb];
            for i in 0..ND {
                let yi = y[r * ND + i];
                if yi != 0.0 {
                    for b in 0..nb {
                        yg[i][b] += yi * g[b];
                    }
                }
            }
        }
        for b in 0..nb {
            for d in 0..ND {
                let mut s = 0.0;
                for i in 0..ND {
                    s += self.j[i][d] * yg[i][b];
                }
                out[b * ND + d] = s;
            }
        }
    }
    fn add_gram(&self, scale: f64, out: &mut [f64]) {
        let nb = self.nb;
        let n = nb * ND;
        for b in 0..nb {
            for b2 in 0..nb {
                let g = scale * self.gram[b * nb + b2];
                if g == 0.0 {
                    continue;
                }
                for d in 0..ND {
                    for d2 in 0..ND {
                        out[(b * ND + d) * n + b2 * ND + d2] += g * self.jtj[d][d2];
                    }
                }
            }
        }
    }
}

/// Leg limits the plan keeps to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlanLimits {
    /// Shortest and longest leg, m.
    pub lo: f64,
    pub hi: f64,
    /// Leg velocity, m/s; acceleration, m/s²; jerk, m/s³.
    pub v: f64,
    pub a: f64,
    pub j: f64,
}

/// The model-predictive controller: model, storage, solver and the
/// platform state it plans from.
#[derive(Debug, Clone)]
pub(crate) struct Mpc {
    dt: f64,
    nb: usize,
    bf: usize,
    n: usize,
    lags: Vec<Lag>,
    /// Tilt gains: felt `f_c += tilt[c][k]·angle_k`, `k` roll, pitch.
    tilt: [[f64; 2]; 3],
    /// Hessian, `n × n`.
    p: Vec<f64>,
    /// `q = hx·x0 + hr·r − λΔ·[u_prev; 0]`: `n × nx`, `n × 6`.
    hx: Vec<f64>,
    hr: Vec<f64>,
    du_weight: f64,
    /// Per-leg rows before scaling: position and velocity at block ends.
    gpos: Vec<f64>,
    /// Time of each block end, s.
    t_end: Vec<f64>,
    brake_s: f64,
    limits: PlanLimits,
    /// Row scales per type.
    scale: [f64; ROW_TYPES],
    kron: Kron,
    q: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    x0: Vec<f64>,
    solver: Admm,
    platform: StewartPlatform,
    budget: Option<Duration>,
    // Plant state.
    pub(crate) pos: [f64; ND],
    pub(crate) vel: [f64; ND],
    pub(crate) u_prev: [f64; ND],
    /// Perceived-error lag states.
    s: Vec<f64>,
    pub(crate) stats: MpcStats,
    /// Test hook: the next this many solves fail.
    pub(crate) inject_failures: u64,
}

/// Exact one-frame step of a double integrator under acceleration `u`.
fn integrate(p: f64, v: f64, u: f64, dt: f64) -> (f64, f64) {
    (p + v * dt + 0.5 * u * dt * dt, v + u * dt)
}

impl Mpc {
    /// For a validated `cfg`, the platform, the frame period and the plan's
    /// leg limits.
    pub(crate) fn new(
        cfg: &MpcConfig,
        platform: StewartPlatform,
        dt: f64,
        limits: PlanLimits,
    ) -> Mpc {
        let nb = cfg.blocks as usize;
        let bf = cfg.block_frames as usize;
        let n = nb * ND;
        let h = nb * bf;
        // Perception models: otolith on f_x, f_y, f_z, canals on the rates.
        let oto = Otolith::default().model();
        let canals = Canal::axes().map(|c| c.model());
        let mut lags = Vec::new();
        let models: [&LagSum; 6] = [&oto, &oto, &oto, &canals[0], &canals[1], &canals[2]];
        for (channel, m) in models.iter().enumerate() {
            for &(c, tau) in &m.terms {
                let a = (-dt / tau).exp();
                lags.push(Lag {
                    channel,
                    a,
                    b: c * (1.0 - a),
                });
            }
        }
        let ns = lags.len();
        let nx = 2 * ND + ns;
        // Tilt gains from the rotation: felt = Rᵀ·(0, 0, g).
        let felt = |roll: f64, pitch: f64| {
            let pose = Pose {
                roll_rad: roll,
                pitch_rad: pitch,
                ..Pose::NEUTRAL
            };
            pose.rotation().matrix().transpose() * nalgebra::Vector3::new(0.0, 0.0, GRAVITY_MPS2)
        };
        let e = 1e-6;
        let (fr, fp) = (felt(e, 0.0), felt(0.0, e));
        let tilt = [[fr.x / e, fp.x / e], [fr.y / e, fp.y / e], [0.0, 0.0]];
        let mut mpc = Mpc {
            dt,
            nb,
            bf,
            n,
            lags,
            tilt,
            p: vec![0.0; n * n],
            hx: vec![0.0; n * nx],
            hr: vec![0.0; n * ND],
            du_weight: cfg.acceleration_change_weight,
            gpos: vec![0.0; 2 * nb * nb],
            t_end: (0..nb).map(|b| ((b + 1) * bf) as f64 * dt).collect(),
            brake_s: limits.v / (2.0 * limits.a),
            limits,
            scale: [
                2.0 / (limits.hi - limits.lo),
                1.0 / limits.v,
                1.0 / limits.a,
                1.0 / (limits.j * dt),
                2.0 / (limits.hi - limits.lo),
            ],
            kron: Kron {
                nb,
                g: vec![0.0; ROW_TYPES * nb * nb],
                gram: vec![0.0; nb * nb],
                j: [[0.0; ND]; ND],
                jtj: [[0.0; ND]; ND],
            },
            q: vec![0.0; n],
            l: vec![0.0; ROW_TYPES * nb * ND],
            u: vec![0.0; ROW_TYPES * nb * ND],
            x0: vec![0.0; nx],
            solver: Admm::new(
                n,
                ROW_TYPES * nb * ND,
                Settings {
                    max_iterations: cfg.max_iterations,
                    // Rows are scaled by their limit: 1 % of a limit's
                    // range (the leg limits behind catch the rest).
                    accept_primal_residual: 0.02,
                    ..Settings::default()
                },
            ),
            platform,
            budget: None,
            pos: [0.0; ND],
            vel: [0.0; ND],
            u_prev: [0.0; ND],
            s: vec![0.0; ns],
            stats: MpcStats::new(),
            inject_failures: 0,
        };
        mpc.build_cost(cfg, h, nx);
        mpc.build_rows();
        mpc
    }

    /// Apply the wall-clock budget (the washout process) or not (`hexacue
    /// sim`, tests: deterministic).
    pub(crate) fn set_budget(&mut self, budget: Option<Duration>) {
        self.budget = budget;
    }

    /// One predicted frame of the linear model from state `x` (`[pos, vel,
    /// lag states]`) with acceleration `u` and vehicle input `r`; writes
    /// the outputs `[perceived error, pos, vel]`.
    fn model_step(&self, x: &mut [f64], u: &[f64; ND], r: &[f64; ND], y: &mut [f64; NY]) {
        let dt = self.dt;
        let mut felt = [0.0; ND];
        for d in 0..ND {
            let (p0, v0) = (x[d], x[ND + d]);
            let (p1, v1) = integrate(p0, v0, u[d], dt);
            x[d] = p1;
            x[ND + d] = v1;
            if d >= 3 {
                felt[d] = (p1 - p0) / dt;
            }
        }
        for c in 0..3 {
            felt[c] = u[c] + self.tilt[c][0] * x[3] + self.tilt[c][1] * x[4];
        }
        let mut perceived = [0.0; ND];
        for (k, lag) in self.lags.iter().enumerate() {
            let s = &mut x[2 * ND + k];
            *s = lag.a * *s + lag.b * (felt[lag.channel] - r[lag.channel]);
            perceived[lag.channel] += *s;
        }
        y[..ND].copy_from_slice(&perceived);
        y[ND..2 * ND].copy_from_slice(&x[..ND]);
        y[2 * ND..].copy_from_slice(&x[ND..2 * ND]);
    }

    /// The constant Hessian and the linear-term maps, from the responses of
    /// the model to unit inputs, unit states and unit vehicle inputs.
    fn build_cost(&mut self, cfg: &MpcConfig, h: usize, nx: usize) {
        let (n, nb, bf) = (self.n, self.nb, self.bf);
        let mut w = [0.0; NY];
        for c in 0..ND {
            w[c] = cfg.perceived_weight[c] / h as f64;
            w[ND + c] = cfg.position_weight[c] / h as f64;
            w[2 * ND + c] = cfg.velocity_weight[c] / h as f64;
        }
        let rows = h * NY;
        // Responses, column-major: theta[j] is the output sequence of input j.
        let response = |init: &[f64], u_of: &dyn Fn(usize) -> [f64; ND], r: [f64; ND]| {
            let mut x = init.to_vec();
            let mut out = vec![0.0; rows];
            let mut y = [0.0; NY];
            for k in 0..h {
                self.model_step(&mut x, &u_of(k), &r, &mut y);
                out[k * NY..(k + 1) * NY].copy_from_slice(&y);
            }
            out
        };
        let zero_x = vec![0.0; nx];
        let theta: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                let (b, d) = (j / ND, j % ND);
                response(
                    &zero_x,
                    &|k| {
                        let mut u = [0.0; ND];
                        if k / bf == b {
                            u[d] = 1.0;
                        }
                        u
                    },
                    [0.0; ND],
                )
            })
            .collect();
        let psi: Vec<Vec<f64>> = (0..nx)
            .map(|i| {
                let mut x = vec![0.0; nx];
                x[i] = 1.0;
                response(&x, &|_| [0.0; ND], [0.0; ND])
            })
            .collect();
        let xi: Vec<Vec<f64>> = (0..ND)
            .map(|c| {
                let mut r = [0.0; ND];
                r[c] = 1.0;
                response(&zero_x, &|_| [0.0; ND], r)
            })
            .collect();
        let dot = |a: &[f64], b: &[f64]| -> f64 {
            let mut s = 0.0;
            for k in 0..rows {
                s += a[k] * w[k % NY] * b[k];
            }
            s
        };
        for i in 0..n {
            for j in i..n {
                let v = dot(&theta[i], &theta[j]);
                self.p[i * n + j] = v;
                self.p[j * n + i] = v;
            }
            for k in 0..nx {
                self.hx[i * nx + k] = dot(&theta[i], &psi[k]);
            }
            for c in 0..ND {
                self.hr[i * ND + c] = dot(&theta[i], &xi[c]);
            }
        }
        // Input penalty over the frames of each block, and the change
        // between blocks (the first block against the last frame's).
        let lu = cfg.acceleration_weight * bf as f64 / h as f64;
        let ld = cfg.acceleration_change_weight;
        for b in 0..nb {
            for d in 0..ND {
                let i = b * ND + d;
                self.p[i * n + i] += lu + ld * if b + 1 < nb { 2.0 } else { 1.0 };
                if b + 1 < nb {
                    let k = (b + 1) * ND + d;
                    self.p[i * n + k] -= ld;
                    self.p[k * n + i] -= ld;
                }
            }
        }
    }

    /// The per-leg rows `G` (scaled) and `GᵀG`.
    fn build_rows(&mut self) {
        let (nb, bf, dt) = (self.nb, self.bf, self.dt);
        // Position and velocity at each block end from unit acceleration
        // over one block, from rest.
        for b2 in 0..nb {
            let (mut p, mut v) = (0.0, 0.0);
            for k in 0..nb * bf {
                let u = if k / bf == b2 { 1.0 } else { 0.0 };
                (p, v) = integrate(p, v, u, dt);
                if (k + 1) % bf == 0 {
                    let b = (k + 1) / bf - 1;
                    self.gpos[b * nb + b2] = p;
                    self.gpos[nb * nb + b * nb + b2] = v;
                }
            }
        }
        let g = &mut self.kron.g;
        for b in 0..nb {
            for b2 in 0..nb {
                let pos = self.gpos[b * nb + b2];
                let vel = self.gpos[nb * nb + b * nb + b2];
                let rows = [
                    pos,
                    vel,
                    if b == b2 { 1.0 } else { 0.0 },
                    if b == b2 {
                        1.0
                    } else if b2 + 1 == b {
                        -1.0
                    } else {
                        0.0
                    },
                    pos + self.brake_s * vel,
                ];
                for (t, v) in rows.iter().enumerate() {
                    g[(t * nb + b) * nb + b2] = v * self.scale[t];
                }
            }
        }
        let r = ROW_TYPES * nb;
        for i in 0..nb {
            for j in 0..nb {
                self.kron.gram[i * nb + j] = (0..r).map(|k| g[k * nb + i] * g[k * nb + j]).sum();
            }
        }
    }

    /// Start from a platform state (pose and velocity; the perception
    /// states at rest, the last acceleration 0) and forget the warm start.
    pub(crate) fn start_from(&mut self, pos: [f64; ND], vel: [f64; ND]) {
        self.pos = pos;
        self.vel = vel;
        self.u_prev = [0.0; ND];
        self.s.fill(0.0);
        self.solver.reset();
    }

    /// Solve this frame's plan for the vehicle input `r` (specific force
    /// with gravity removed, m/s², and angular rate, rad/s); the first
    /// block's acceleration, or why there is none.
    pub(crate) fn solve(&mut self, r: &[f64; ND]) -> Result<[f64; ND], QpFailure> {
        let started = Instant::now();
        self.stats.solves += 1;
        let result = self.solve_inner(r, started);
        self.stats.record(started.elapsed());
        if result.is_err() {
            self.stats.fallbacks += 1;
        }
        result
    }

    fn solve_inner(&mut self, r: &[f64; ND], started: Instant) -> Result<[f64; ND], QpFailure> {
        if self.inject_failures > 0 {
            self.inject_failures -= 1;
            self.solver.reset();
            return Err(QpFailure::NotConverged);
        }
        let (n, nb) = (self.n, self.nb);
        // Legs and the Jacobian d(legs)/d(pose) by differences.
        let pose = Pose::from_array(self.pos);
        let l0 = self.platform.inverse(&pose);
        if !l0.iter().all(|v| v.is_finite()) {
            return Err(QpFailure::NotFinite);
        }
        let hstep = 1e-6;
        for d in 0..ND {
            let mut p = self.pos;
            p[d] += hstep;
            let l1 = self.platform.inverse(&Pose::from_array(p));
            for i in 0..ND {
                self.kron.j[i][d] = (l1[i] - l0[i]) / hstep;
            }
        }
        for a in 0..ND {
            for b in 0..ND {
                self.kron.jtj[a][b] = (0..ND).map(|i| self.kron.j[i][a] * self.kron.j[i][b]).sum();
            }
        }
        let jv: [f64; ND] =
            core::array::from_fn(|i| (0..ND).map(|d| self.kron.j[i][d] * self.vel[d]).sum());
        let ju: [f64; ND] =
            core::array::from_fn(|i| (0..ND).map(|d| self.kron.j[i][d] * self.u_prev[d]).sum());
        // Bounds per row: (type·nb + b)·6 + leg.
        let lim = self.limits;
        for i in 0..ND {
            let (lo, hi) = (lim.lo.min(l0[i]), lim.hi.max(l0[i]));
            let v_lim = lim.v.max(jv[i].abs());
            let a_lim = lim.a.max(ju[i].abs());
            let j_lim = lim.j * self.dt;
            for b in 0..nb {
                let t = self.t_end[b];
                let rows: [(f64, f64, f64); ROW_TYPES] = [
                    (l0[i] + jv[i] * t, lo, hi),
                    (jv[i], -v_lim, v_lim),
                    (0.0, -a_lim, a_lim),
                    (if b == 0 { -ju[i] } else { 0.0 }, -j_lim, j_lim),
                    (l0[i] + jv[i] * (t + self.brake_s), lo, hi),
                ];
                for (ty, (off, lo, hi)) in rows.into_iter().enumerate() {
                    let k = (ty * nb + b) * ND + i;
                    self.l[k] = (lo - off) * self.scale[ty];
                    self.u[k] = (hi - off) * self.scale[ty];
                }
            }
        }
        // Linear term.
        let nx = self.x0.len();
        self.x0[..ND].copy_from_slice(&self.pos);
        self.x0[ND..2 * ND].copy_from_slice(&self.vel);
        self.x0[2 * ND..].copy_from_slice(&self.s);
        for i in 0..n {
            let mut s = 0.0;
            let hx = &self.hx[i * nx..(i + 1) * nx];
            for k in 0..nx {
                s += hx[k] * self.x0[k];
            }
            for c in 0..ND {
                s += self.hr[i * ND + c] * r[c];
            }
            if i < ND {
                s -= self.du_weight * self.u_prev[i];
            }
            self.q[i] = s;
        }
        let deadline = self.budget.map(|b| started + b);
        let solved = self
            .solver
            .solve(&self.p, &self.q, &self.kron, &self.l, &self.u, deadline)?;
        self.stats.last_iterations = solved.iterations;
        self.stats.inaccurate += u64::from(!solved.accurate);
        let x = self.solver.x();
        let u0: [f64; ND] = core::array::from_fn(|d| x[d]);
        if !u0.iter().all(|v| v.is_finite()) {
            self.solver.reset();
            return Err(QpFailure::NotFinite);
        }
        Ok(u0)
    }

    /// The pose after one frame of acceleration `u` from the present state
    /// (not yet taken over: see [`Mpc::advance`]).
    pub(crate) fn predict(&self, u: &[f64; ND]) -> ([f64; ND], [f64; ND]) {
        let mut p = [0.0; ND];
        let mut v = [0.0; ND];
        for d in 0..ND {
            (p[d], v[d]) = integrate(self.pos[d], self.vel[d], u[d], self.dt);
        }
        (p, v)
    }

    /// Take over this frame's platform state (the commanded pose and its
    /// velocity), the acceleration that led there and the vehicle input,
    /// and advance the perception states.
    pub(crate) fn advance(&mut self, pos: [f64; ND], vel: [f64; ND], r: &[f64; ND]) {
        let dt = self.dt;
        let mut felt = [0.0; ND];
        let mut u = [0.0; ND];
        for d in 0..ND {
            u[d] = (vel[d] - self.vel[d]) / dt;
            if d >= 3 {
                felt[d] = (pos[d] - self.pos[d]) / dt;
            }
        }
        for c in 0..3 {
            felt[c] = u[c] + self.tilt[c][0] * pos[3] + self.tilt[c][1] * pos[4];
        }
        for (k, lag) in self.lags.iter().enumerate() {
            self.s[k] = crate::filters::flush(
                lag.a * self.s[k] + lag.b * (felt[lag.channel] - r[lag.channel]),
            );
        }
        self.pos = pos;
        self.vel = vel;
        self.u_prev = u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexacue_common::config::kinematics::KinematicsConfig;

    fn mpc() -> Mpc {
        let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("rig");
        let n = rig.neutral_leg_length_m();
        Mpc::new(
            &MpcConfig::default(),
            rig,
            0.02,
            PlanLimits {
                lo: n - 0.1,
                hi: n + 0.1,
                v: 0.3,
                a: 3.0,
                j: 100.0,
            },
        )
    }

    #[test]
    fn the_tilt_gains_are_gravity_in_the_tilted_frame() {
        let m = mpc();
        // Nose-up pitch puts gravity on −x; roll right on +y (the classical
        // channel's pitch = −asin(f_x/g), roll = asin(f_y/g)).
        assert!((m.tilt[0][1] + GRAVITY_MPS2).abs() < 1e-3, "{:?}", m.tilt);
        assert!((m.tilt[1][0] - GRAVITY_MPS2).abs() < 1e-3, "{:?}", m.tilt);
        assert!(m.tilt[0][0].abs() < 1e-3 && m.tilt[1][1].abs() < 1e-3);
    }

    #[test]
    fn the_kronecker_operators_match_a_dense_matrix() {
        let mut m = mpc();
        for i in 0..ND {
            for d in 0..ND {
                m.kron.j[i][d] = ((i * 7 + d * 3) as f64).sin();
            }
        }
        for a in 0..ND {
            for b in 0..ND {
                m.kron.jtj[a][b] = (0..ND).map(|i| m.kron.j[i][a] * m.kron.j[i][b]).sum();
            }
        }
        let k = &m.kron;
        let (rows, n) = (k.rows(), m.n);
        // Dense A = G ⊗ J.
        let mut dense = vec![0.0; rows * n];
        for r in 0..k.per_leg_rows() {
            for i in 0..ND {
                for b in 0..k.nb {
                    for d in 0..ND {
                        dense[(r * ND + i) * n + b * ND + d] = k.g[r * k.nb + b] * k.j[i][d];
                    }
                }
            }
        }
        let dc = crate::qp::DenseConstraints {
            m: rows,
            n,
            a: dense,
        };
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
        let y: Vec<f64> = (0..rows).map(|i| (i as f64 * 0.11).sin()).collect();
        let (mut a1, mut a2) = (vec![0.0; rows], vec![0.0; rows]);
        k.mul(&x, &mut a1);
        dc.mul(&x, &mut a2);
        let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
        k.mul_t(&y, &mut t1);
        dc.mul_t(&y, &mut t2);
        let (mut g1, mut g2) = (vec![0.0; n * n], vec![0.0; n * n]);
        k.add_gram(0.5, &mut g1);
        dc.add_gram(0.5, &mut g2);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        assert!(close(&a1, &a2));
        assert!(close(&t1, &t2));
        assert!(close(&g1, &g2));
    }

    #[test]
    fn a_sustained_surge_is_cued_by_acceleration_then_tilt_within_the_legs() {
        // 2 m/s² forward held for 5 s: after a second the rider feels a
        // good part of it (acceleration plus the tilt, pitch < 0 puts
        // gravity on +x), and every leg stays within the plan's limits.
        let mut m = mpc();
        let r = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut first_ax = 0.0;
        let mut legs_ok = true;
        let lim = m.limits;
        for k in 0..250 {
            let u = m.solve(&r).expect("solves");
            if k == 50 {
                // Felt surge after 1 s: acceleration plus gravity of the tilt.
                first_ax = u[0] + m.tilt[0][1] * m.pos[4];
            }
            let (p, v) = m.predict(&u);
            m.advance(p, v, &r);
            let legs = m.platform.inverse(&Pose::from_array(p));
            legs_ok &= legs
                .iter()
                .all(|l| *l >= lim.lo - 2e-3 && *l <= lim.hi + 2e-3);
        }
        assert!(first_ax > 0.3, "felt surge after 1 s {first_ax}");
        assert!(m.pos[4] < -0.02, "pitch {}", m.pos[4]);
        assert!(legs_ok);
        assert_eq!(m.stats.fallbacks, 0);
    }
}
