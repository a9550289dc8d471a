//! A small dense convex QP solver for the model-predictive mode:
//! `minimize ½xᵀPx + qᵀx subject to l ≤ Ax ≤ u`, `P` symmetric positive
//! semi-definite, by the alternating direction method of multipliers as in
//! OSQP (Stellato, Banjac, Goulart, Bemporad & Boyd, "OSQP: an operator
//! splitting solver for quadratic programs", Mathematical Programming
//! Computation 12, 2020, Algorithm 1), with dense storage allocated once.
//!
//! Each iteration solves `(P + σI + ρAᵀA)·x̃ = σx − q + Aᵀ(ρz − y)` with a
//! Cholesky factor computed at the start of the solve (and again when ρ is
//! adapted), relaxes by α, projects onto `[l, u]` and updates the dual `y`.
//! Every solve starts from the last solution `(x, z, y)` (warm start) and
//! the last ρ. The constraint matrix enters through [`Constraints`] (its
//! products and its Gram matrix `AᵀA`), so a structured `A` — the MPC's is
//! a Kronecker product — costs what its structure costs.
//!
//! Termination (OSQP §3.4): `‖Ax − z‖∞ ≤ ε_abs + ε_rel·max(‖Ax‖∞, ‖z‖∞)`
//! and `‖Px + q + Aᵀy‖∞ ≤ ε_abs + ε_rel·max(‖Px‖∞, ‖Aᵀy‖∞, ‖q‖∞)`.

use std::time::Instant;

/// The constraint matrix `A` (`rows × n`) as operators.
pub trait Constraints {
    /// Rows of `A`.
    fn rows(&self) -> usize;
    /// `out = A·x`.
    fn mul(&self, x: &[f64], out: &mut [f64]);
    /// `out = Aᵀ·y`.
    fn mul_t(&self, y: &[f64], out: &mut [f64]);
    /// `out += scale·AᵀA` (row-major `n × n`).
    fn add_gram(&self, scale: f64, out: &mut [f64]);
}

/// A dense row-major `A`.
#[derive(Debug, Clone)]
pub struct DenseConstraints {
    /// Rows.
    pub m: usize,
    /// Columns.
    pub n: usize,
    /// Row-major entries, `m × n`.
    pub a: Vec<f64>,
}

impl Constraints for DenseConstraints {
    fn rows(&self) -> usize {
        self.m
    }
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.m) {
            let row = &self.a[i * self.n..(i + 1) * self.n];
            *o = row.iter().zip(x).map(|(a, b)| a * b).sum();
        }
    }
    fn mul_t(&self, y: &[f64], out: &mut [f64]) {
        out[..self.n].fill(0.0);
        for (i, yi) in y.iter().enumerate().take(self.m) {
            let row = &self.a[i * self.n..(i + 1) * self.n];
            for (o, a) in out.iter_mut().zip(row) {
                *o += a * yi;
            }
        }
    }
    fn add_gram(&self, scale: f64, out: &mut [f64]) {
        let n = self.n;
        for i in 0..self.m {
            let row = &self.a[i * n..(i + 1) * n];
            for (r, ar) in row.iter().enumerate() {
                if *ar == 0.0 {
                    continue;
                }
                for (c, ac) in row.iter().enumerate() {
                    out[r * n + c] += scale * ar * ac;
                }
            }
        }
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Absolute tolerance ε_abs.
    pub eps_abs: f64,
    /// Relative tolerance ε_rel.
    pub eps_rel: f64,
    /// Regularization σ.
    pub sigma: f64,
    /// Relaxation α in (0, 2).
    pub alpha: f64,
    /// Most iterations.
    pub max_iterations: u32,
    /// Residuals checked every this many iterations.
    pub check_every: u32,
    /// Adapt ρ (OSQP §5.2) at the checks when the residual ratio is off by
    /// more than 5×.
    pub adaptive_rho: bool,
    /// At the iteration limit, accept the iterate if its primal residual
    /// `‖Ax − z‖∞` is at most this (OSQP's "solved inaccurate"); 0: never.
    pub accept_primal_residual: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            eps_abs: 1e-4,
            eps_rel: 1e-3,
            sigma: 1e-6,
            alpha: 1.6,
            max_iterations: 4000,
            check_every: 10,
            adaptive_rho: true,
            accept_primal_residual: 0.0,
        }
    }
}

/// A solve that did not give a usable solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum QpFailure {
    /// A non-finite number appeared (bad data or a diverging iterate).
    #[error("non-finite iterate")]
    NotFinite,
    /// `P + σI + ρAᵀA` was not positive definite.
    #[error("the KKT matrix is not positive definite")]
    NotPositiveDefinite,
    /// Not converged within the iteration limit.
    #[error("not converged within the iteration limit")]
    NotConverged,
    /// The deadline passed before convergence.
    #[error("over the time budget")]
    OverBudget,
}

/// What a successful solve did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Solved {
    /// Iterations run.
    pub iterations: u32,
    /// Primal residual `‖Ax − z‖∞`.
    pub primal_residual: f64,
    /// Dual residual `‖Px + q + Aᵀy‖∞`.
    pub dual_residual: f64,
    /// Both tolerances met (else accepted at the iteration limit by
    /// [`Settings::accept_primal_residual`]).
    pub accurate: bool,
}

/// Solver state and storage for one problem size.
#[derive(Debug, Clone)]
pub struct Admm {
    n: usize,
    m: usize,
    settings: Settings,
    rho: f64,
    /// Cholesky factor (lower, row-major `n × n`).
    chol: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    y: Vec<f64>,
    // Work vectors.
    rhs: Vec<f64>,
    xt: Vec<f64>,
    ax: Vec<f64>,
    w: Vec<f64>,
    px: Vec<f64>,
}

impl Admm {
    /// Storage for `n` variables and `m` constraint rows; starts at 0.
    pub fn new(n: usize, m: usize, settings: Settings) -> Admm {
        Admm {
            n,
            m,
            settings,
            rho: 0.1,
            chol: vec![0.0; n * n],
            x: vec![0.0; n],
            z: vec![0.0; m],
            y: vec![0.0; m],
            rhs: vec![0.0; n],
            xt: vec![0.0; n],
            ax: vec![0.0; m],
            w: vec![0.0; m],
            px: vec![0.0; n],
        }
    }

    /// The last solution.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The dual variables of the last solve.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Forget the warm start (x, z, y to 0, ρ to its initial value).
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.z.fill(0.0);
        self.y.fill(0.0);
        self.rho = 0.1;
    }

    /// Solve; `p` row-major `n × n`. Starts from the last solution. On a
    /// failure the warm start is reset (the next solve starts at 0).
    pub fn solve(
        &mut self,
        p: &[f64],
        q: &[f64],
        a: &impl Constraints,
        l: &[f64],
        u: &[f64],
        deadline: Option<Instant>,
    ) -> Result<Solved, QpFailure> {
        let r = self.run(p, q, a, l, u, deadline);
        if r.is_err() {
            self.reset();
        }
        r
    }

    fn run(
        &mut self,
        p: &[f64],
        q: &[f64],
        a: &impl Constraints,
        l: &[f64],
        u: &[f64],
        deadline: Option<Instant>,
    ) -> Result<Solved, QpFailure> {
        let (n, m) = (self.n, self.m);
        debug_assert_eq!(a.rows(), m);
        let s = self.settings;
        // Keep the warm-start z inside the bounds.
        for i in 0..m {
            self.z[i] = self.z[i].clamp(l[i], u[i]);
        }
        self.factor(p, a)?;
        let mut k = 0;
        while k < s.max_iterations {
            k += 1;
            // rhs = σx − q + Aᵀ(ρz − y)
            for i in 0..m {
                self.w[i] = self.rho * self.z[i] - self.y[i];
            }
            a.mul_t(&self.w, &mut self.rhs);
            for i in 0..n {
                self.rhs[i] += s.sigma * self.x[i] - q[i];
            }
            self.xt.copy_from_slice(&self.rhs);
            cholesky_solve(&self.chol, n, &mut self.xt);
            a.mul(&self.xt, &mut self.ax);
            for i in 0..n {
                self.x[i] = s.alpha * self.xt[i] + (1.0 - s.alpha) * self.x[i];
            }
            for i in 0..m {
                let v = s.alpha * self.ax[i] + (1.0 - s.alpha) * self.z[i];
                let z = (v + self.y[i] / self.rho).clamp(l[i], u[i]);
                self.y[i] += self.rho * (v - z);
                self.z[i] = z;
            }
            if k % s.check_every == 0 || k == s.max_iterations {
                let res = self.residuals(p, q, a);
                if !(res.0.is_finite() && res.1.is_finite()) {
                    return Err(QpFailure::NotFinite);
                }
                let (rp, rd, ep, ed, scale_p, scale_d) = res;
                let accurate = rp <= ep && rd <= ed;
                if accurate || (k == s.max_iterations && rp <= s.accept_primal_residual) {
                    return Ok(Solved {
                        iterations: k,
                        primal_residual: rp,
                        dual_residual: rd,
                        accurate,
                    });
                }
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    return Err(QpFailure::OverBudget);
                }
                if s.adaptive_rho {
                    let ratio = ((rp / scale_p.max(1e-12)) / (rd / scale_d.max(1e-12)).max(1e-12))
                        .sqrt()
                        .clamp(1e-3, 1e3);
                    if !(0.2..=5.0).contains(&ratio) {
                        self.rho = (self.rho * ratio).clamp(1e-6, 1e6);
                        self.factor(p, a)?;
                    }
                }
            }
        }
        Err(QpFailure::NotConverged)
    }

    /// Factor `P + σI + ρAᵀA`.
    fn factor(&mut self, p: &[f64], a: &impl Constraints) -> Result<(), QpFailure> {
        let n = self.n;
        self.chol.copy_from_slice(&p[..n * n]);
        for i in 0..n {
            self.chol[i * n + i] += self.settings.sigma;
        }
        a.add_gram(self.rho, &mut self.chol);
        cholesky_in_place(&mut self.chol, n)
    }

    /// `(r_p, r_d, ε_p, ε_d, primal scale, dual scale)` of the iterate.
    fn residuals(
        &mut self,
        p: &[f64],
        q: &[f64],
        a: &impl Constraints,
    ) -> (f64, f64, f64, f64, f64, f64) {
        let (n, m) = (self.n, self.m);
        let s = self.settings;
        a.mul(&self.x, &mut self.ax);
        let mut rp: f64 = 0.0;
        let mut ax_n: f64 = 0.0;
        let mut z_n: f64 = 0.0;
        for i in 0..m {
            rp = rp.max((self.ax[i] - self.z[i]).abs());
            ax_n = ax_n.max(self.ax[i].abs());
            z_n = z_n.max(self.z[i].abs());
        }
        for i in 0..n {
            let row = &p[i * n..(i + 1) * n];
            self.px[i] = row.iter().zip(&self.x).map(|(a, b)| a * b).sum();
        }
        a.mul_t(&self.y, &mut self.rhs);
        let (mut rd, mut px_n, mut aty_n, mut q_n): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            rd = rd.max((self.px[i] + q[i] + self.rhs[i]).abs());
            px_n = px_n.max(self.px[i].abs());
            aty_n = aty_n.max(self.rhs[i].abs());
            q_n = q_n.max(q[i].abs());
        }
        let scale_p = ax_n.max(z_n);
        let scale_d = px_n.max(aty_n).max(q_n);
        (
            rp,
            rd,
            s.eps_abs + s.eps_rel * scale_p,
            s.eps_abs + s.eps_rel * scale_d,
            scale_p,
            scale_d,
        )
    }
}

/// Cholesky `M = LLᵀ` in place (row-major, the lower triangle becomes `L`).
pub(crate) fn cholesky_in_place(mat: &mut [f64], n: usize) -> Result<(), QpFailure> {
    for j in 0..n {
        let mut d = mat[j * n + j];
        for k in 0..j {
            d -= mat[j * n + k] * mat[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(QpFailure::NotPositiveDefinite);
        }
        let d = d.sqrt();
        mat[j * n + j] = d;
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut s = mat[i * n + j];
            for k in 0..j {
                s -= mat[i * n + k] * mat[j * n + k];
            }
            mat[i * n + j] = s * inv;
        }
    }
    Ok(())
}

/// Solve `LLᵀx = b` in place with the factor of [`cholesky_in_place`].
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(m: usize, n: usize, a: &[f64]) -> DenseConstraints {
        DenseConstraints {
            m,
            n,
            a: a.to_vec(),
        }
    }

    #[test]
    fn the_osqp_example_qp() {
        // OSQP's documentation example: P = [[4, 1], [1, 2]], q = [1, 1],
        // A = [[1, 1], [1, 0], [0, 1]], l = [1, 0, 0], u = [1, 0.7, 0.7];
        // solution x = (0.3, 0.7): on x₀ + x₁ = 1 with x₁ at its bound 0.7,
        // Px + q = (2.9, 2.7) = −Aᵀy with y = (−2.9, 0, 0.2).
        let p = [4.0, 1.0, 1.0, 2.0];
        let q = [1.0, 1.0];
        let a = dense(3, 2, &[1.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
        let (l, u) = ([1.0, 0.0, 0.0], [1.0, 0.7, 0.7]);
        let mut s = Admm::new(
            2,
            3,
            Settings {
                eps_abs: 1e-8,
                eps_rel: 1e-8,
                ..Settings::default()
            },
        );
        let r = s.solve(&p, &q, &a, &l, &u, None).expect("solves");
        let x = s.x();
        assert!(
            (x[0] - 0.3).abs() < 1e-5 && (x[1] - 0.7).abs() < 1e-5,
            "{x:?} {r:?}"
        );
    }

    #[test]
    fn an_unconstrained_qp_gives_the_newton_point() {
        // Constraints far away: x = −P⁻¹q.
        let p = [2.0, 0.5, 0.5, 1.0];
        let q = [-1.0, 2.0];
        let a = dense(2, 2, &[1.0, 0.0, 0.0, 1.0]);
        let (l, u) = ([-100.0, -100.0], [100.0, 100.0]);
        let mut s = Admm::new(2, 2, Settings::default());
        s.solve(&p, &q, &a, &l, &u, None).expect("solves");
        // P⁻¹ = [[1, −0.5], [−0.5, 2]]/1.75.
        let want = [(1.0 + 1.0) / 1.75, (-0.5 - 4.0) / 1.75];
        for i in 0..2 {
            assert!((s.x()[i] - want[i]).abs() < 1e-3, "{:?} vs {want:?}", s.x());
        }
    }

    #[test]
    fn a_box_qp_projects_and_satisfies_kkt() {
        // minimize ½‖x − c‖² in a box: x = clamp(c).
        let n = 6;
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            p[i * n + i] = 1.0;
        }
        let c: [f64; 6] = [3.0, -2.0, 0.5, -0.25, 10.0, -10.0];
        let q: Vec<f64> = c.iter().map(|v| -v).collect();
        let mut eye = vec![0.0; n * n];
        for i in 0..n {
            eye[i * n + i] = 1.0;
        }
        let a = dense(n, n, &eye);
        let l = [-1.0; 6];
        let u = [1.0; 6];
        let mut s = Admm::new(
            n,
            n,
            Settings {
                eps_abs: 1e-7,
                eps_rel: 1e-7,
                ..Settings::default()
            },
        );
        s.solve(&p, &q, &a, &l, &u, None).expect("solves");
        for i in 0..n {
            assert!(
                (s.x()[i] - c[i].clamp(-1.0, 1.0)).abs() < 1e-5,
                "{:?}",
                s.x()
            );
        }
    }

    #[test]
    fn a_warm_start_converges_in_fewer_iterations() {
        // A random-ish coupled QP solved twice: the second solve starts at
        // the solution and stops at the first check.
        let n = 8;
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                p[i * n + j] = 1.0 / (1.0 + (i as f64 - j as f64).abs());
            }
            p[i * n + i] += 1.0;
        }
        let q: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() * 5.0).collect();
        let mut am = vec![0.0; 2 * n * n];
        for i in 0..n {
            am[i * n + i] = 1.0;
            for j in 0..=i {
                am[(n + i) * n + j] = 0.3;
            }
        }
        let a = dense(2 * n, n, &am);
        let l = vec![-0.5; 2 * n];
        let u = vec![0.5; 2 * n];
        let mut s = Admm::new(n, 2 * n, Settings::default());
        let cold = s.solve(&p, &q, &a, &l, &u, None).expect("cold");
        let warm = s.solve(&p, &q, &a, &l, &u, None).expect("warm");
        assert!(warm.iterations < cold.iterations, "{cold:?} {warm:?}");
        // Feasible to the tolerance, and no better point along a few
        // feasible directions (a check of optimality independent of ADMM).
        let mut ax = vec![0.0; 2 * n];
        a.mul(s.x(), &mut ax);
        for v in &ax {
            assert!(v.abs() <= 0.5 + 1e-3, "{ax:?}");
        }
        let cost = |x: &[f64]| {
            let mut c = 0.0;
            for i in 0..n {
                c += q[i] * x[i];
                for j in 0..n {
                    c += 0.5 * x[i] * p[i * n + j] * x[j];
                }
            }
            c
        };
        let best = cost(s.x());
        for k in 0..n {
            for d in [-1e-2, 1e-2] {
                let mut x = s.x().to_vec();
                x[k] += d;
                a.mul(&x, &mut ax);
                if ax.iter().all(|v| v.abs() <= 0.5) {
                    assert!(cost(&x) >= best - 1e-3, "coordinate {k} {d}");
                }
            }
        }
    }

    #[test]
    fn an_infeasible_qp_is_not_reported_solved() {
        // x ≥ 1 and x ≤ −1 (two rows on one variable).
        let p = [1.0];
        let q = [0.0];
        let a = dense(2, 1, &[1.0, 1.0]);
        let (l, u) = ([1.0, -10.0], [10.0, -1.0]);
        let mut s = Admm::new(
            1,
            2,
            Settings {
                max_iterations: 500,
                ..Settings::default()
            },
        );
        assert!(s.solve(&p, &q, &a, &l, &u, None).is_err());
    }

    #[test]
    fn cholesky_refuses_an_indefinite_matrix() {
        let mut m = [1.0, 2.0, 2.0, 1.0];
        assert_eq!(
            cholesky_in_place(&mut m, 2),
            Err(QpFailure::NotPositiveDefinite)
        );
    }
}
