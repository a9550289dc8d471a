//! Exact first-order-hold (FOH) discretization of the small linear systems
//! the washout is built from, recomputed every frame from the current
//! parameters.
//!
//! For `ẋ = A·x + B·u` with the input linear between samples (`u_k` at the
//! start, `u_{k+1}` at the end of the frame of length `T`):
//!
//! `x_{k+1} = Φ·x_k + T·(φ₁ − φ₂)(AT)·B·u_k + T·φ₂(AT)·B·u_{k+1}`
//!
//! with `Φ = φ₀(AT) = e^{AT}`, `φ₁(M) = Σ Mⁿ/(n+1)!`, `φ₂(M) = Σ Mⁿ/(n+2)!`.
//! FOH is exact for piecewise-linear inputs and, unlike a zero-order hold,
//! adds no half-sample delay, so the discrete filters match the paper's
//! continuous transfer functions to O((ωT)²).
//!
//! The 2-state systems are companion forms `A = [[0, 1], [−a₀, −a₁]]`
//! (`a₀ = ω²`, `a₁ = 2ζω`). By Cayley–Hamilton `Mⁿ = αₙ·I + βₙ·M` with
//! `αₙ₊₁ = −det(M)·βₙ`, `βₙ₊₁ = αₙ + tr(M)·βₙ`, so the three matrix series
//! reduce to six scalar series: no matrix products, no case split between
//! under-, critically and over-damped, no cancellation at small ω.

/// Number of series terms available (reached only for ‖AT‖ near the
/// validated maximum; typical frames need 8–12).
const MAX_TERMS: usize = 40;
/// Series truncation: stop when a term is below this relative size.
const EPS: f64 = 1e-17;

/// `1/n!` for `n < MAX_TERMS + 2` (so the loops need no division).
const INV_FACT: [f64; MAX_TERMS + 2] = {
    let mut t = [1.0; MAX_TERMS + 2];
    let mut n = 1;
    while n < MAX_TERMS + 2 {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

/// Scalar `φ₀, φ₁, φ₂` of `z`.
pub(crate) fn phis_scalar(z: f64) -> (f64, f64, f64) {
    if z.abs() > 1.0 {
        let e = z.exp();
        let p1 = (e - 1.0) / z;
        return (e, p1, (p1 - 1.0) / z);
    }
    // Σ zⁿ/(n+k)!, k = 0, 1, 2, from the same powers.
    let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
    let mut zn = 1.0; // zⁿ
    for n in 0..MAX_TERMS {
        s0 += zn * INV_FACT[n];
        s1 += zn * INV_FACT[n + 1];
        s2 += zn * INV_FACT[n + 2];
        zn *= z;
        if (zn * INV_FACT[n + 1]).abs() < EPS {
            break;
        }
    }
    (s0, s1, s2)
}

/// FOH step of a scalar system `ẋ = −a·x + b·u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foh1 {
    /// `e^{−aT}`.
    pub phi: f64,
    /// Weight of `u_k`.
    pub g0: f64,
    /// Weight of `u_{k+1}`.
    pub g1: f64,
}

impl Foh1 {
    /// Discretize `ẋ = −a·x + b·u` over `t`.
    pub fn new(a: f64, b: f64, t: f64) -> Self {
        let (p0, p1, p2) = phis_scalar(-a * t);
        Foh1 {
            phi: p0,
            g0: t * (p1 - p2) * b,
            g1: t * p2 * b,
        }
    }

    /// `x_{k+1}` from `x_k`, `u_k`, `u_{k+1}`.
    #[inline]
    pub fn step(&self, x: f64, u0: f64, u1: f64) -> f64 {
        self.phi * x + self.g0 * u0 + self.g1 * u1
    }
}

/// FOH step of the companion system `ẍ = −a₀·x − a₁·ẋ + b·u`, state
/// `[x, ẋ]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foh2 {
    /// `e^{AT}`, row-major.
    pub phi: [[f64; 2]; 2],
    /// Weight vector of `u_k`.
    pub g0: [f64; 2],
    /// Weight vector of `u_{k+1}`.
    pub g1: [f64; 2],
}

impl Foh2 {
    /// Discretize `ẍ = −a0·x − a1·ẋ + b·u` over `t`.
    pub fn new(a0: f64, a1: f64, b: f64, t: f64) -> Self {
        // Scaling and squaring: evaluate the series at M/2ˢ with
        // ‖M/2ˢ‖ ≤ ½ (ν bounds the spectral radius of M = A·T).
        let nu = (a1.abs() + a0.abs().sqrt()) * t;
        let mut squarings = 0;
        let mut ts = t;
        // ν·ts/t, halved exactly with ts (no division per halving).
        let mut nu_s = nu;
        while nu_s > 0.5 && squarings < 60 {
            ts *= 0.5;
            nu_s *= 0.5;
            squarings += 1;
        }
        // M' = A·ts: tr(M') = −a1·ts, det(M') = a0·ts².
        let mut tr = -a1 * ts;
        let mut det = a0 * ts * ts;
        // Scale of M' entries, for the truncation test.
        let m_norm = 1.0 + ts + a0 * ts + a1 * ts;
        // φ_k(M') = sa[k]·I + sb[k]·M': Σ αₙ/(n+k)!, Σ βₙ/(n+k)!.
        let mut sa = [0.0; 3];
        let mut sb = [0.0; 3];
        let (mut alpha, mut beta) = (1.0, 0.0);
        for n in 0..MAX_TERMS {
            for k in 0..3 {
                sa[k] += alpha * INV_FACT[n + k];
                sb[k] += beta * INV_FACT[n + k];
            }
            let next_alpha = -det * beta;
            let next_beta = alpha + tr * beta;
            alpha = next_alpha;
            beta = next_beta;
            if (alpha.abs() + beta.abs() * m_norm) * INV_FACT[n + 1] < EPS {
                break;
            }
        }
        // Doubling: φ₀(2M) = φ₀², φ₁(2M) = ½(φ₀ + I)φ₁,
        // φ₂(2M) = ¼(2φ₂ + φ₁²); products in the basis {I, M'} use
        // M'² = tr·M' − det·I; then M' → 2M' halves the M-coefficients.
        let mul = |(p, q): (f64, f64), (r, u): (f64, f64), tr: f64, det: f64| {
            (p * r - q * u * det, p * u + q * r + q * u * tr)
        };
        for _ in 0..squarings {
            let f0 = (sa[0], sb[0]);
            let f1 = (sa[1], sb[1]);
            let f2 = (sa[2], sb[2]);
            let n0 = mul(f0, f0, tr, det);
            let n1 = mul((f0.0 + 1.0, f0.1), f1, tr, det);
            let f1sq = mul(f1, f1, tr, det);
            let n1 = (0.5 * n1.0, 0.5 * n1.1);
            let n2 = (0.25 * (2.0 * f2.0 + f1sq.0), 0.25 * (2.0 * f2.1 + f1sq.1));
            sa = [n0.0, n1.0, n2.0];
            sb = [0.5 * n0.1, 0.5 * n1.1, 0.5 * n2.1];
            tr *= 2.0;
            det *= 4.0;
        }
        // φ_k(M) = sa[k]·I + sb[k]·M.
        let phi = [
            [sa[0], sb[0] * t],
            [-sb[0] * a0 * t, sa[0] - sb[0] * a1 * t],
        ];
        // φ_k(M)·[0, 1]ᵀ = [sb·T, sa − sb·a1·T].
        let col = |k: usize| [sb[k] * t, sa[k] - sb[k] * a1 * t];
        let c1 = col(1);
        let c2 = col(2);
        Foh2 {
            phi,
            g0: [t * (c1[0] - c2[0]) * b, t * (c1[1] - c2[1]) * b],
            g1: [t * c2[0] * b, t * c2[1] * b],
        }
    }

    /// `[x, ẋ]_{k+1}` from `[x, ẋ]_k`, `u_k`, `u_{k+1}`.
    #[inline]
    pub fn step(&self, s: [f64; 2], u0: f64, u1: f64) -> [f64; 2] {
        [
            self.phi[0][0] * s[0] + self.phi[0][1] * s[1] + self.g0[0] * u0 + self.g1[0] * u1,
            self.phi[1][0] * s[0] + self.phi[1][1] * s[1] + self.g0[1] * u0 + self.g1[1] * u1,
        ]
    }
}

/// [`Foh1`] of the last parameters, recomputed only when they change
/// (bit-for-bit), so fixed cutoffs cost nothing per frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Cached1 {
    key: [f64; 3],
    foh: Option<Foh1>,
}

impl Cached1 {
    /// The discretization of `ẋ = −a·x + b·u` over `t`.
    #[inline]
    pub fn get(&mut self, a: f64, b: f64, t: f64) -> Foh1 {
        let key = [a, b, t];
        match self.foh {
            Some(f) if self.key == key => f,
            _ => {
                let f = Foh1::new(a, b, t);
                self.key = key;
                self.foh = Some(f);
                f
            }
        }
    }
}

/// [`Foh2`] of the last parameters, recomputed only when they change.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Cached2 {
    key: [f64; 4],
    foh: Option<Foh2>,
}

impl Cached2 {
    /// The discretization of `ẍ = −a0·x − a1·ẋ + b·u` over `t`.
    #[inline]
    pub fn get(&mut self, a0: f64, a1: f64, b: f64, t: f64) -> Foh2 {
        let key = [a0, a1, b, t];
        match self.foh {
            Some(f) if self.key == key => f,
            _ => {
                let f = Foh2::new(a0, a1, b, t);
                self.key = key;
                self.foh = Some(f);
                f
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix4;

    /// Reference: the augmented-matrix exponential (Van Loan) by a long
    /// Taylor series with scaling and squaring, for
    /// `[[A, B, 0], [0, 0, 1], [0, 0, 0]]·T`.
    fn reference(a0: f64, a1: f64, b: f64, t: f64) -> ([[f64; 2]; 2], [f64; 2], [f64; 2]) {
        let mut m = Matrix4::zeros();
        m[(0, 1)] = 1.0;
        m[(1, 0)] = -a0;
        m[(1, 1)] = -a1;
        m[(1, 2)] = b;
        m[(2, 3)] = 1.0 / t;
        let m = m * t / 1024.0;
        let mut e = Matrix4::identity();
        let mut term = Matrix4::identity();
        for n in 1..30 {
            term = term * m / n as f64;
            e += term;
        }
        for _ in 0..10 {
            e = e * e;
        }
        // e = [[Φ, Γ₁, Γ₂], ...]: Γ₁ = ∫e^{Aσ}dσ·B, Γ₂ = ∫e^{Aσ}(T−σ)/T dσ·B.
        let phi = [[e[(0, 0)], e[(0, 1)]], [e[(1, 0)], e[(1, 1)]]];
        let gam1 = [e[(0, 2)], e[(1, 2)]];
        let gam2 = [e[(0, 3)], e[(1, 3)]];
        // x_{k+1} = Φx + Γ₁u_k + Γ₂(u_{k+1} − u_k).
        (phi, [gam1[0] - gam2[0], gam1[1] - gam2[1]], gam2)
    }

    #[test]
    fn companion_matches_van_loan_reference() {
        let cases = [
            (0.05, 1.0, 0.02),
            (1.0, 0.2, 0.02),
            (2.5, 1.0, 0.02),
            (8.0, 0.7, 0.02),
            (20.0, 3.0, 0.02),
            (50.0, 0.05, 0.02),
            // The validated extremes: ‖A·T‖ ≈ 35, the series needs squaring.
            (50.0, 3.0, 0.1),
            (50.0, 0.05, 0.1),
        ];
        for &(w, z, t) in &cases {
            let (a0, a1, b) = (w * w, 2.0 * z * w, w * w);
            let got = Foh2::new(a0, a1, b, t);
            let (phi, g0, g1) = reference(a0, a1, b, t);
            for i in 0..2 {
                for j in 0..2 {
                    assert!((got.phi[i][j] - phi[i][j]).abs() < 1e-12 * (1.0 + phi[i][j].abs()));
                }
                let scale = g0[i].abs() + g1[i].abs();
                assert!(
                    (got.g0[i] - g0[i]).abs() < 1e-10 * scale,
                    "w {w} g0 {:?} {:?}",
                    got.g0,
                    g0
                );
                assert!(
                    (got.g1[i] - g1[i]).abs() < 1e-10 * scale,
                    "w {w} g1 {:?} {:?}",
                    got.g1,
                    g1
                );
            }
        }
    }

    #[test]
    fn scalar_matches_closed_form_on_both_branches() {
        for &a in &[0.016, 1.0, 10.0, 49.0, 200.0] {
            let t = 0.02;
            let f = Foh1::new(a, a, t);
            // Closed form: ∫₀ᵀ e^{−aσ}dσ·b and the ramp part.
            let phi = (-a * t).exp();
            let m0 = (1.0 - phi) / a;
            let m1 = (t - m0) / a;
            assert!((f.phi - phi).abs() < 1e-14);
            assert!(
                (f.g1 - a * m1 / t).abs() < 1e-9 * f.g1.abs().max(1e-12),
                "a {a}"
            );
            assert!((f.g0 + f.g1 - a * m0).abs() < 1e-12, "a {a}");
        }
    }

    #[test]
    fn foh_is_exact_for_a_ramp() {
        // ẍ + a1ẋ + a0x = u with u = t: compare with a fine RK4 integration.
        let (a0, a1) = (6.25, 5.0);
        let t = 0.02;
        let d = Foh2::new(a0, a1, 1.0, t);
        let mut s = [0.0, 0.0];
        for k in 0..100 {
            s = d.step(s, k as f64 * t, (k + 1) as f64 * t);
        }
        let f = |x: &nalgebra::Vector3<f64>| {
            nalgebra::Vector3::new(x[1], x[2] - a0 * x[0] - a1 * x[1], 1.0)
        };
        let mut x = nalgebra::Vector3::new(0.0, 0.0, 0.0);
        let h = t / 100.0;
        for _ in 0..10_000 {
            let k1 = f(&x);
            let k2 = f(&(x + k1 * h / 2.0));
            let k3 = f(&(x + k2 * h / 2.0));
            let k4 = f(&(x + k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * h / 6.0;
        }
        assert!((s[0] - x[0]).abs() < 1e-12, "{} vs {}", s[0], x[0]);
        assert!((s[1] - x[1]).abs() < 1e-12, "{} vs {}", s[1], x[1]);
    }
}
