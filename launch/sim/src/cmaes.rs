//! A small CMA-ES (covariance matrix adaptation evolution strategy), the
//! optimizer of `hexacue tune`.
//!
//! The (μ/μ_W, λ)-CMA-ES of Hansen, "The CMA Evolution Strategy: A
//! Tutorial" (arXiv:1604.00772), with its default parameters (Table 1:
//! λ = 4 + ⌊3 ln n⌋, μ = ⌊λ/2⌋, positive recombination weights
//! ln((λ+1)/2) − ln i), cumulative step-size adaptation (eqs. 43–44), the
//! rank-one and rank-μ covariance update with the h_σ stall (eqs. 45–47),
//! and the eigendecomposition of C (nalgebra's `SymmetricEigen`) every
//! generation for sampling y = B·D·z and for C^(−1/2).
//!
//! Ask/tell: [`Cmaes::ask`] gives λ points, the caller ranks them (best
//! first) by whatever order it needs — the tuner ranks every feasible
//! candidate above every infeasible one — and [`Cmaes::tell`] updates.
//! Only the ranks enter, so the method is invariant to any monotone
//! transform of the objective.
//!
//! Why our own and not the `cmaes` crate (0.2.2): that crate brings rayon,
//! rand 0.8 and statrs, and by default plotters with TrueType fonts — tens
//! of crates for a fresh 2-core build — while this is ~250 lines on
//! nalgebra, which the workspace has already. Its random numbers are our
//! own [`Rng`] (xoshiro256** seeded by splitmix64, normals by
//! Box–Muller), so a run is reproducible from `--seed` on any platform.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// xoshiro256** (Blackman & Vigna, "Scrambled linear pseudorandom number
/// generators", 2018), seeded through splitmix64; normal deviates by the
/// Box–Muller transform.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// Seeded: the four state words are splitmix64 of `seed`.
    pub fn new(seed: u64) -> Rng {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in (0, 1) (never 0, so its logarithm is finite).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal deviate.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// The strategy's state.
#[derive(Debug, Clone)]
pub struct Cmaes {
    n: usize,
    lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    generation: usize,
    rng: Rng,
    /// The last `ask`'s steps y = B·D·z (x = m + σ·y).
    ys: Vec<DVector<f64>>,
}

impl Cmaes {
    /// Start at `mean` with step size `sigma`, `lambda` points a
    /// generation (`None`: the tutorial's 4 + ⌊3 ln n⌋), seeded.
    pub fn new(mean: &[f64], sigma: f64, lambda: Option<usize>, seed: u64) -> Cmaes {
        let n = mean.len().max(1);
        let nf = n as f64;
        let lambda = lambda
            .unwrap_or(4 + (3.0 * nf.ln()).floor() as usize)
            .max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Cmaes {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean: DVector::from_fn(n, |i, _| mean.get(i).copied().unwrap_or(0.0)),
            sigma,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            rng: Rng::new(seed),
            ys: Vec::new(),
        }
    }

    /// Points a generation.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// The current mean (the strategy's estimate of the optimum).
    pub fn mean(&self) -> &[f64] {
        self.mean.as_slice()
    }

    /// The current step size.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Generations told so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// λ new points x_k = m + σ·B·D·z_k, z_k ~ N(0, I) (eqs. 38–40).
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let bd = &self.b * DMatrix::from_diagonal(&self.d);
        self.ys = (0..self.lambda)
            .map(|_| {
                let z = DVector::from_fn(self.n, |_, _| self.rng.normal());
                &bd * z
            })
            .collect();
        self.ys
            .iter()
            .map(|y| (&self.mean + y * self.sigma).as_slice().to_vec())
            .collect()
    }

    /// Update from the ranking of the last [`Cmaes::ask`]'s points:
    /// `order[0]` is the index of the best point, and so on (at least μ
    /// indices).
    pub fn tell(&mut self, order: &[usize]) {
        assert!(
            order.len() >= self.mu && order.iter().all(|&i| i < self.ys.len()),
            "tell: rank at least μ of the points asked"
        );
        let nf = self.n as f64;
        // Selection and recombination (eq. 41, c_m = 1).
        let mut y_w = DVector::zeros(self.n);
        for (w, &i) in self.weights.iter().zip(order) {
            y_w += &self.ys[i] * *w;
        }
        self.mean += &y_w * self.sigma;
        // C^(−1/2) = B·D⁻¹·Bᵀ.
        let inv_sqrt_c =
            &self.b * DMatrix::from_diagonal(&self.d.map(|x| 1.0 / x)) * self.b.transpose();
        // Step-size control (eqs. 43–44).
        self.p_sigma = &self.p_sigma * (1.0 - self.c_sigma)
            + (&inv_sqrt_c * &y_w) * (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        let ps_norm = self.p_sigma.norm();
        self.generation += 1;
        let h_sigma = ps_norm
            / (1.0 - (1.0 - self.c_sigma).powi(2 * self.generation as i32)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * self.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        // Covariance (eqs. 45–47), positive weights only (Σ w = 1).
        self.p_c = &self.p_c * (1.0 - self.c_c)
            + &y_w * (h * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt());
        let delta_h = (1.0 - h) * self.c_c * (2.0 - self.c_c);
        let mut rank_mu = DMatrix::zeros(self.n, self.n);
        for (w, &i) in self.weights.iter().zip(order) {
            let y = &self.ys[i];
            rank_mu += y * y.transpose() * *w;
        }
        self.c = &self.c * (1.0 - self.c_1 - self.c_mu + self.c_1 * delta_h)
            + &self.p_c * self.p_c.transpose() * self.c_1
            + rank_mu * self.c_mu;
        self.sigma *= ((self.c_sigma / self.d_sigma) * (ps_norm / self.chi_n - 1.0)).exp();
        // Eigendecomposition of the symmetrized C.
        let sym = (&self.c + self.c.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym.clone());
        self.c = sym;
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(|l| l.max(1e-20).sqrt());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rng_is_reproducible_and_its_normals_are_standard() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        assert_eq!(a.next_u64(), b.next_u64());
        assert_ne!(Rng::new(7).next_u64(), Rng::new(8).next_u64());
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| a.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
    }
}
