//! RK4 over one frame, in as many equal substeps as the stiffness at the
//! frame's speed needs (and at least as the configured cap asks).
//!
//! The fast modes are the tyre model's lateral/yaw modes. Linearized about
//! straight running at horizontal speed u (unsaturated tyres, whose slope
//! C·sech² only lowers the stiffness), with the slip angles referred to
//! u_s = max(u, u_ref), (v̇, ṙ) = A(u)·(v, r) + …
//!
//! ```text
//! A(u) = ⎡ −(C_f + C_r)/(m·u_s)            −(C_f·l_f − C_r·l_r)/(m·u_s) − u ⎤
//!        ⎣ −(C_f·l_f − C_r·l_r)/(I_z·u_s)  −(C_f·l_f² + C_r·l_r²)/(I_z·u_s) ⎦
//! ```
//!
//! whose spectral radius ρ(A(u)) has a closed form (2×2); it is largest,
//! and constant, below u_ref. The lean mode has the fixed |λ| = ωn (ζ ≤ 1)
//! or ωn·(ζ + √(ζ² − 1)); the longitudinal mode −2·½ρCdA·u/m and the road
//! terms are slow. About straight running the state is block-triangular in
//! (u) → (v, r) → (φ, φ̇) (the planar coupling v·r and F_yf·sin δ of the
//! speed vanishes there), so these blocks give the spectrum.
//!
//! Per frame: |λ_max| is the larger of the bound at the frame-start speed
//! and at the speed extrapolated to the frame end with the start
//! acceleration, and n = max(⌈dt/max_substep⌉, ⌈dt·|λ_max|/c⌉). It is a
//! function of the frame-start state and the input only (deterministic),
//! and the frame-start derivative is reused as the first RK4 stage.

use hexacue_common::config::dynamics::DynamicsConfig;

use crate::model::{deriv, hold_lean, ix, Controls, Eval, Params, Vector};
use crate::near::Anchors;

/// Most substeps in one frame (a bound for absurd configs; never reached
/// with realistic ones: at most 3 per 20 ms with the defaults, see the tests).
pub const MAX_SUBSTEPS: u32 = 100_000;

/// Constants of the substep choice, derived once from the config.
#[derive(Debug, Clone, PartialEq)]
pub struct Stiffness {
    /// (C_f + C_r)/m, m/s².
    a_c: f64,
    /// (C_f·l_f² + C_r·l_r²)/I_z, m/s².
    d_c: f64,
    /// (C_f·l_f − C_r·l_r)/m, m²/s².
    e_m: f64,
    /// (C_f·l_f − C_r·l_r)/I_z, 1/s².
    e_i: f64,
    /// |λ| of the lean mode, 1/s.
    lean: f64,
    /// 1/stability_factor.
    inv_c: f64,
    /// 1/max_substep_s, 1/s.
    inv_h_max: f64,
}

impl Stiffness {
    /// From a validated config.
    pub fn new(cfg: &DynamicsConfig) -> Self {
        let (cf, cr) = (
            cfg.tyre.cornering_stiffness_front_n_per_rad,
            cfg.tyre.cornering_stiffness_rear_n_per_rad,
        );
        let lr = cfg.cg_ahead_of_rear_m;
        let lf = cfg.wheelbase_m - lr;
        let (m, iz) = (cfg.mass_kg, cfg.yaw_inertia_kg_m2);
        let e = cf * lf - cr * lr;
        let (wn, zeta) = (cfg.lean.natural_freq_rad_s, cfg.lean.damping_ratio);
        Stiffness {
            a_c: (cf + cr) / m,
            d_c: (cf * lf * lf + cr * lr * lr) / iz,
            e_m: e / m,
            e_i: e / iz,
            lean: wn * (zeta + (zeta * zeta - 1.0).max(0.0).sqrt()).max(1.0),
            inv_c: 1.0 / cfg.integrator.stability_factor,
            inv_h_max: 1.0 / cfg.integrator.max_substep_s,
        }
    }

    /// Spectral radius of the tyre model's A(u) at horizontal speed `u`
    /// with the slips referred to `u_slip` > 0, 1/s.
    pub fn tyre_radius(&self, u_slip: f64, u: f64) -> f64 {
        let inv_u = 1.0 / u_slip;
        let (a, d) = (self.a_c * inv_u, self.d_c * inv_u);
        // A = [[−a, b], [c, −d]] with b·c = (e_m/u_s + u)·(e_i/u_s).
        let bc = (self.e_m * inv_u + u) * (self.e_i * inv_u);
        let half = 0.5 * (a + d);
        let det = a * d - bc;
        let disc = half * half - det;
        if disc >= 0.0 {
            half + disc.sqrt()
        } else {
            det.sqrt()
        }
    }
}

/// Bound on |λ| of the fastest mode at horizontal speed `u_h`, 1/s.
pub fn lambda_max(p: &Params, u_h: f64) -> f64 {
    let s = &p.stiffness;
    s.tyre_radius(u_h.max(p.u_ref), u_h).max(s.lean)
}

/// Substeps for a frame of `dt` from state `x0`, whose derivative is `dx0`
/// (`e0` its evaluation).
pub fn substeps(p: &Params, x0: &Vector, dx0: &Vector, e0: &Eval, dt: f64) -> u32 {
    let s = &p.stiffness;
    // The small bias keeps dt = k·h from rounding up to k + 1 substeps.
    let bias = 1.0 - 1e-12;
    let n_cap = (dt * s.inv_h_max * bias).ceil();
    let u_end = (x0[ix::U] + dx0[ix::U] * dt).max(0.0) * e0.cos_g;
    let lambda = lambda_max(p, e0.u_h).max(lambda_max(p, u_end));
    let n_stiff = (dt * lambda * s.inv_c * bias).ceil();
    // Both are finite and ≥ 0 here; the cast saturates anyway.
    (n_cap.max(n_stiff) as u32).clamp(1, MAX_SUBSTEPS)
}

/// RK4 step of length `h` from `x` whose derivative `k1` is known; the
/// speed is clamped at zero afterwards (the bicycle never reverses) and the
/// lean held within its limit.
#[inline(always)]
fn rk4_from<const FLAT: bool>(
    p: &Params,
    x: &Vector,
    k1: &Vector,
    c: &Controls,
    h: f64,
    an: &mut Anchors,
) -> Vector {
    let k2 = deriv::<FLAT>(p, &(x + k1 * (0.5 * h)), c, an).0;
    let k3 = deriv::<FLAT>(p, &(x + k2 * (0.5 * h)), c, an).0;
    let k4 = deriv::<FLAT>(p, &(x + k3 * h), c, an).0;
    let mut next = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    if next[ix::U] < 0.0 {
        next[ix::U] = 0.0;
    }
    hold_lean(p, &mut next);
    next
}

/// One classical RK4 step of length `h`.
pub fn rk4_step<const FLAT: bool>(
    p: &Params,
    x: &Vector,
    c: &Controls,
    h: f64,
    an: &mut Anchors,
) -> Vector {
    let k1 = deriv::<FLAT>(p, x, c, an).0;
    rk4_from::<FLAT>(p, x, &k1, c, h, an)
}

/// Advance `x0` by `dt` > 0 with `c` held; returns the state and the number
/// of substeps used (0 when the derivative is exactly zero: at rest). `an` must be fresh (`Anchors::default()`); it comes
/// back anchored at `x0` for the end-of-frame output.
pub fn advance(p: &Params, x0: &Vector, c: &Controls, dt: f64, an: &mut Anchors) -> (Vector, u32) {
    if p.terrain.is_flat() {
        advance_on::<true>(p, x0, c, dt, an)
    } else {
        advance_on::<false>(p, x0, c, dt, an)
    }
}

fn advance_on<const FLAT: bool>(
    p: &Params,
    x0: &Vector,
    c: &Controls,
    dt: f64,
    an: &mut Anchors,
) -> (Vector, u32) {
    let (k1, e0) = deriv::<FLAT>(p, x0, c, an);
    if k1.iter().all(|&v| v == 0.0) {
        // At rest with nothing moving: every stage is x0 again (the anchors
        // return their exact values at Δ = 0), so RK4 returns x0 bit for bit.
        return (*x0, 0);
    }
    let n = substeps(p, x0, &k1, &e0, dt);
    let h = dt / f64::from(n);
    let mut x = rk4_from::<FLAT>(p, x0, &k1, c, h, an);
    for _ in 1..n {
        x = rk4_step::<FLAT>(p, &x, c, h, an);
    }
    (x, n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::eval;
    use nalgebra::Matrix2;

    fn params(cfg: &DynamicsConfig) -> Params {
        Params::new(cfg)
    }

    /// Spectral radius of the (v_d, r_d) block of the Jacobian of the model
    /// itself, by central differences.
    fn numeric_radius(p: &Params, u: f64, steer: f64) -> f64 {
        let c = Controls::new(p, steer, 0.0, 0.0);
        let mut x = Vector::zeros();
        x[ix::U] = u;
        // The steady state of the tyre model at this steer (neutral steer).
        x[ix::R] = u * steer / p.wb;
        x[ix::V] = p.lr * x[ix::R];
        let e = 1e-7;
        let mut j = Matrix2::zeros();
        for (col, i) in [ix::V, ix::R].into_iter().enumerate() {
            let (mut a, mut b) = (x, x);
            a[i] += e;
            b[i] -= e;
            let mut an = Anchors::default();
            let fa = eval::<true>(p, &a, &c, &mut an).dx;
            let fb = eval::<true>(p, &b, &c, &mut Anchors::default()).dx;
            for (row, k) in [ix::V, ix::R].into_iter().enumerate() {
                j[(row, col)] = (fa[k] - fb[k]) / (2.0 * e);
            }
        }
        j.complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn bound_matches_the_model_jacobian() {
        // Default (neutral steer) and an understeering and an oversteering
        // bicycle: the closed form equals the Jacobian's spectral radius in
        // the linear range, and bounds it with saturated tyres.
        let mut under = DynamicsConfig::default();
        under.tyre.cornering_stiffness_rear_n_per_rad = 14000.0;
        let mut over = DynamicsConfig::default();
        over.tyre.cornering_stiffness_front_n_per_rad = 9000.0;
        for cfg in [DynamicsConfig::default(), under, over] {
            let p = params(&cfg);
            for u in [0.5, 1.2, 1.5, 1.9, 2.0, 3.0, 6.0, 12.0] {
                let bound = lambda_max(&p, u);
                let lateral = numeric_radius(&p, u, 0.0);
                assert!(
                    (lateral - bound).abs() <= 1e-5 * bound || bound == p.stiffness.lean,
                    "u {u}: bound {bound} vs Jacobian {lateral}"
                );
                let saturated = numeric_radius(&p, u, 0.6);
                assert!(
                    saturated <= bound * (1.0 + 1e-6),
                    "u {u}: {saturated} > {bound}"
                );
            }
        }
    }

    #[test]
    fn substeps_follow_the_stiffness() {
        let cfg = DynamicsConfig::default();
        let p = params(&cfg);
        let c = Controls::new(&p, 0.3, 0.0, 0.0);
        let n_at = |u: f64| {
            let mut x = Vector::zeros();
            x[ix::U] = u;
            let (dx, e) = deriv::<true>(&p, &x, &c, &mut Anchors::default());
            substeps(&p, &x, &dx, &e, 0.02)
        };
        // Below u_ref = 2 m/s the slips are referred to u_ref: the yaw mode's
        // |λ| = 514 /s·(1 m/s)/2 m/s = 257 /s, 20 ms · 257/2 → 3 substeps.
        assert_eq!(n_at(0.0), 3);
        assert_eq!(n_at(0.9), 3);
        assert_eq!(n_at(2.5), 3);
        assert_eq!(n_at(3.0), 2);
        // Cruising: |λ| = 514/u → one substep from 5.2 m/s (20 ms · 514/u ≤ 2).
        assert_eq!(n_at(6.0), 1);
        assert_eq!(n_at(10.0), 1);
        let worst = (0..400).map(|i| n_at(0.01 * f64::from(i))).max();
        assert_eq!(worst, Some(3));
        // Every choice keeps h·|λ| within the stability factor.
        for i in 0..1000 {
            let u = 0.02 * f64::from(i);
            let h = 0.02 / f64::from(n_at(u));
            let hl = h * lambda_max(&p, u);
            assert!(
                hl <= cfg.integrator.stability_factor + 1e-9,
                "u {u}: h·λ {hl}"
            );
        }
        // The cap still applies.
        let mut fine = DynamicsConfig::default();
        fine.integrator.max_substep_s = 0.002;
        let pf = params(&fine);
        let x = Vector::zeros();
        let (dx, e) = deriv::<true>(&pf, &x, &c, &mut Anchors::default());
        assert_eq!(substeps(&pf, &x, &dx, &e, 0.02), 10);
    }

    #[test]
    fn one_fixed_substep_per_frame_is_unstable_at_low_speed() {
        // Held at 1.9 m/s in a gentle turn, |λ| ≈ 257 /s: a single 20 ms RK4
        // step has h·λ ≈ 5.1, outside the stability region: the yaw rate
        // oscillates from frame to frame, growing until the tyres saturate
        // (tanh bounds it). The adaptive frames settle on the steady turn.
        let p = params(&DynamicsConfig::default());
        let c = Controls::new(&p, 0.01, 0.0, 0.0);
        let mut x = Vector::zeros();
        x[ix::U] = 1.9;
        let (mut fixed, mut adaptive) = (x, x);
        let mut swing: f64 = 0.0;
        for i in 0..100 {
            let last = fixed[ix::R];
            fixed = rk4_step::<true>(&p, &fixed, &c, 0.02, &mut Anchors::default());
            fixed[ix::U] = 1.9;
            if i >= 50 {
                swing = swing.max((fixed[ix::R] - last).abs());
            }
            adaptive = advance(&p, &adaptive, &c, 0.02, &mut Anchors::default()).0;
            adaptive[ix::U] = 1.9;
        }
        // Below u_ref the steady turn is the kinematic one, u·tan δ/L.
        let r_ss = 1.9 * 0.01f64.tan() / p.wb;
        // The fixed step ends in a limit cycle around r ≈ −0.021 rad/s: the
        // wrong sign, swinging by ≈ 2·10⁻⁴ rad/s every frame.
        assert!(
            fixed[ix::R] < 0.0 && swing > 0.005 * r_ss,
            "fixed step: r = {}, swing {swing} rad/s per frame",
            fixed[ix::R]
        );
        assert!(
            (adaptive[ix::R] - r_ss).abs() < 1e-3 * r_ss,
            "adaptive: r = {} vs {r_ss}",
            adaptive[ix::R]
        );
    }

    #[test]
    fn braking_into_the_stiff_range_counts_the_frame_end() {
        // Full brake from just above 2.57 m/s, where the yaw mode stiffens
        // past 2 substeps' worth within the frame: the extrapolated end speed
        // sets n.
        let cfg = DynamicsConfig::default();
        let p = params(&cfg);
        let c = Controls::new(&p, 0.0, 0.0, 1.0);
        let mut x = Vector::zeros();
        x[ix::U] = 2.6;
        let (dx, e) = deriv::<true>(&p, &x, &c, &mut Anchors::default());
        let u_end = x[ix::U] + dx[ix::U] * 0.02;
        assert!(u_end < 2.55, "{u_end}");
        let c_max = cfg.integrator.stability_factor;
        let n_start = (0.02 * lambda_max(&p, 2.6) / c_max).ceil();
        let n = substeps(&p, &x, &dx, &e, 0.02);
        assert!(f64::from(n) > n_start, "{n} vs {n_start}");
        assert!(0.02 / f64::from(n) * lambda_max(&p, u_end) <= c_max + 1e-9);
    }
}
