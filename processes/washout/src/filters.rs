//! The washout's linear filters in a state-space form whose states are the
//! physical outputs (platform position and velocity, tilt specific force and
//! its rate, high-passed angle), discretized exactly (first-order hold, see
//! [`crate::discretize`]) every frame at the current parameters. A cutoff
//! change therefore changes only how the states evolve from now on; it never
//! jumps an output.

use crate::discretize::{Cached1, Cached2};

/// States below this magnitude are set to 0: a filter at rest decays
/// exponentially forever, and products of such states become subnormal
/// numbers, whose arithmetic is slow (a 600 s ride ending at rest ran 4×
/// slower). 1e-150 m (rad, m/s²) is far below any effect; the products of
/// two states stay normal.
const FLUSH: f64 = 1e-150;

/// `x`, or 0 below [`FLUSH`].
#[inline(always)]
pub(crate) fn flush(x: f64) -> f64 {
    if x.abs() < FLUSH {
        0.0
    } else {
        x
    }
}

/// Output of one translational axis at the end of the frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct TranslationalOut {
    /// Platform position, m.
    pub position: f64,
    /// Platform acceleration = high-passed specific force, m/s².
    pub acceleration: f64,
}

/// One translational axis: `p/a = s/(s+ω_b) · 1/(s²+2ζωs+ω²)` (order 3) or
/// `1/(s²+2ζωs+ω²)` (order 2), i.e. the high-pass `s²/(…)` (·`s/(s+ω_b)`)
/// followed by double integration, realised as
/// `p̈ = u − 2ζω·ṗ − ω²·p`, `u = a − w`, `ẇ = ω_b·(a − w)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct TranslationalAxis {
    /// Return-filter state (order 3), m/s².
    w: f64,
    /// Previous input `a`.
    a_prev: f64,
    /// Previous high-passed (order 3) input `u`.
    u_prev: f64,
    /// `[p, ṗ]`.
    pv: [f64; 2],
    ret: Cached1,
    osc: Cached2,
}

impl TranslationalAxis {
    /// Advance one frame with input `a` (scaled specific force minus the
    /// expected gravity, m/s²); `return_omega` is `Some(ω_b)` for order 3.
    pub fn step(
        &mut self,
        a: f64,
        omega: f64,
        zeta: f64,
        return_omega: Option<f64>,
        dt: f64,
    ) -> TranslationalOut {
        let u = match return_omega {
            Some(wb) => {
                self.w = self.ret.get(wb, wb, dt).step(self.w, self.a_prev, a);
                a - self.w
            }
            None => a,
        };
        let (a0, a1) = (omega * omega, 2.0 * zeta * omega);
        self.pv = self
            .osc
            .get(a0, a1, 1.0, dt)
            .step(self.pv, self.u_prev, u)
            .map(flush);
        self.w = flush(self.w);
        self.a_prev = flush(a);
        self.u_prev = flush(u);
        TranslationalOut {
            position: self.pv[0],
            acceleration: u - a1 * self.pv[1] - a0 * self.pv[0],
        }
    }
}

impl TranslationalAxis {
    /// Set the platform position and velocity (the model-predictive mode
    /// keeps the classical filters on its state, so that a fallback frame
    /// or a switch of mode goes on from it).
    pub fn set_motion(&mut self, position: f64, velocity: f64) {
        self.pv = [flush(position), flush(velocity)];
    }
}

/// Second-order low-pass `ω²/(s²+2ζωs+ω²)` with states `[y, ẏ]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Lowpass2 {
    s: [f64; 2],
    u_prev: f64,
    foh: Cached2,
}

impl Lowpass2 {
    /// Advance one frame; returns `y`.
    pub fn step(&mut self, u: f64, omega: f64, zeta: f64, dt: f64) -> f64 {
        let a0 = omega * omega;
        self.s = self
            .foh
            .get(a0, 2.0 * zeta * omega, a0, dt)
            .step(self.s, self.u_prev, u)
            .map(flush);
        self.u_prev = flush(u);
        self.s[0]
    }
}

/// First-order high-pass on an angular rate, integrated to an angle:
/// `θ_H/θ̇ = 1/(s+ω)` (so `θ̇_H/θ̇ = s/(s+ω)`), state `θ_H`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct RateHighpass {
    angle: f64,
    u_prev: f64,
    foh: Cached1,
}

impl RateHighpass {
    /// Advance one frame with rate `u`; returns `(θ_H, θ̇_H)`.
    pub fn step(&mut self, u: f64, omega: f64, dt: f64) -> (f64, f64) {
        self.angle = flush(
            self.foh
                .get(omega, 1.0, dt)
                .step(self.angle, self.u_prev, u),
        );
        self.u_prev = flush(u);
        (self.angle, u - omega * self.angle)
    }
}

impl RateHighpass {
    /// The high-passed angle, rad.
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// Set the high-passed angle, rad.
    pub fn set_angle(&mut self, angle: f64) {
        self.angle = flush(angle);
    }
}

/// First-order low-pass `ω/(s+ω)` (the LFSF estimator).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Lowpass1 {
    y: f64,
    u_prev: f64,
    foh: Cached1,
}

impl Lowpass1 {
    /// Advance one frame; returns `y`.
    pub fn step(&mut self, u: f64, omega: f64, dt: f64) -> f64 {
        self.y = flush(self.foh.get(omega, omega, dt).step(self.y, self.u_prev, u));
        self.u_prev = flush(u);
        self.y
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::discretize::Foh2;
    use nalgebra::Complex;
    use std::f64::consts::PI;

    const DT: f64 = 0.02;
    /// Test frequencies, Hz: integer samples per period at 50 Hz.
    const FREQS_HZ: [f64; 6] = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0];

    /// Drive `sys` (input → outputs) with `sin(2πf·t)` sampled at `DT` until
    /// steady state, then fit each output as `Im{H·e^{jΩt}}` by projection
    /// over whole periods; returns the fitted `H` per output.
    pub(crate) fn measure<const N: usize>(
        f_hz: f64,
        mut sys: impl FnMut(f64) -> [f64; N],
    ) -> [Complex<f64>; N] {
        let w = 2.0 * PI * f_hz;
        let per_period = (1.0 / (f_hz * DT)).round() as usize;
        let settle = 5000;
        let periods = (2000 / per_period).max(2);
        let n = per_period * periods;
        let mut acc = [Complex::new(0.0, 0.0); N];
        for k in 0..settle + n {
            let t = k as f64 * DT;
            let y = sys((w * t).sin());
            if k >= settle {
                for (a, yi) in acc.iter_mut().zip(y) {
                    // y ≈ Re(H)·sin + Im(H)·cos.
                    *a += Complex::new(yi * (w * t).sin(), yi * (w * t).cos());
                }
            }
        }
        acc.map(|a| a * (2.0 / n as f64))
    }

    /// |H_meas/H_true − 1| in amplitude < 1 %, phase difference < 1°.
    pub(crate) fn assert_close(what: &str, f_hz: f64, got: Complex<f64>, want: Complex<f64>) {
        let amp = got.norm() / want.norm();
        let mut dphi = (got.arg() - want.arg()).to_degrees();
        while dphi > 180.0 {
            dphi -= 360.0;
        }
        while dphi < -180.0 {
            dphi += 360.0;
        }
        assert!(
            (amp - 1.0).abs() < 0.01 && dphi.abs() < 1.0,
            "{what} at {f_hz} Hz: amplitude ratio {amp:.5} (|H| {:.5}), phase error {dphi:.4}°",
            want.norm()
        );
    }

    fn jw(f_hz: f64) -> Complex<f64> {
        Complex::new(0.0, 2.0 * PI * f_hz)
    }

    #[test]
    fn second_order_highpass_matches_continuous_tf() {
        for &(w, z) in &[(2.5, 1.0), (1.0, 0.7), (4.0, 0.5)] {
            for f in FREQS_HZ {
                let mut ax = TranslationalAxis::default();
                let [acc, pos] = measure(f, |u| {
                    let o = ax.step(u, w, z, None, DT);
                    [o.acceleration, o.position]
                });
                let s = jw(f);
                let den = s * s + s * (2.0 * z * w) + w * w;
                assert_close("HPF2 s²/(s²+2ζωs+ω²)", f, acc, s * s / den);
                assert_close(
                    "HPF2 position 1/(s²+2ζωs+ω²)",
                    f,
                    pos,
                    Complex::new(1.0, 0.0) / den,
                );
            }
        }
    }

    #[test]
    fn third_order_highpass_matches_continuous_tf() {
        for &(w, z, wb) in &[(2.5, 1.0, 0.25), (4.0, 0.7, 0.4)] {
            for f in FREQS_HZ {
                let mut ax = TranslationalAxis::default();
                let [acc, pos] = measure(f, |u| {
                    let o = ax.step(u, w, z, Some(wb), DT);
                    [o.acceleration, o.position]
                });
                let s = jw(f);
                let den = (s * s + s * (2.0 * z * w) + w * w) * (s + wb);
                assert_close("HPF3 s³/((s²+2ζωs+ω²)(s+ω_b))", f, acc, s * s * s / den);
                assert_close("HPF3 position", f, pos, s / den);
            }
        }
    }

    #[test]
    fn second_order_lowpass_matches_continuous_tf() {
        for &(w, z) in &[(5.0, 1.0), (8.0, 1.0), (3.0, 0.5)] {
            for f in FREQS_HZ {
                let mut lp = Lowpass2::default();
                let [y] = measure(f, |u| [lp.step(u, w, z, DT)]);
                let s = jw(f);
                let want = Complex::new(w * w, 0.0) / (s * s + s * (2.0 * z * w) + w * w);
                assert_close("LPF2 ω²/(s²+2ζωs+ω²)", f, y, want);
            }
        }
    }

    #[test]
    fn first_order_rate_highpass_matches_continuous_tf() {
        for &w in &[0.4, 1.0, 3.0] {
            for f in FREQS_HZ {
                let mut hp = RateHighpass::default();
                let [angle, rate] = measure(f, |u| {
                    let (a, r) = hp.step(u, w, DT);
                    [a, r]
                });
                let s = jw(f);
                assert_close("HPF1 s/(s+ω)", f, rate, s / (s + w));
                assert_close(
                    "HPF1 angle 1/(s+ω)",
                    f,
                    angle,
                    Complex::new(1.0, 0.0) / (s + w),
                );
            }
        }
    }

    #[test]
    fn first_order_lowpass_matches_continuous_tf() {
        for f in FREQS_HZ {
            let mut lp = Lowpass1::default();
            let [y] = measure(f, |u| [lp.step(u, 5.0, DT)]);
            let s = jw(f);
            assert_close("LPF1 ω/(s+ω)", f, y, Complex::new(5.0, 0.0) / (s + 5.0));
        }
    }

    /// Platform position after `secs` of a constant acceleration `a`.
    fn step_response(a: f64, w: f64, z: f64, wb: Option<f64>, secs: f64) -> f64 {
        let mut ax = TranslationalAxis::default();
        let mut p = 0.0;
        for _ in 0..(secs / DT) as usize {
            p = ax.step(a, w, z, wb, DT).position;
        }
        p
    }

    #[test]
    fn second_order_step_leaves_offset_third_order_returns() {
        let (a, w, z) = (1.5, 2.5, 1.0);
        let p2 = step_response(a, w, z, None, 60.0);
        assert!(
            (p2 - a / (w * w)).abs() < 1e-6 * a / (w * w),
            "order 2 offset {p2}, a/ω² = {}",
            a / (w * w)
        );
        let p3 = step_response(a, w, z, Some(0.25), 120.0);
        let peak3 = (1..300)
            .map(|k| step_response(a, w, z, Some(0.25), k as f64 * 0.1))
            .fold(0.0, f64::max);
        assert!(peak3 > 0.05, "order 3 moves first: peak {peak3}");
        assert!(p3.abs() < 1e-6, "order 3 returns to neutral: {p3}");
    }

    /// Largest |Δ output| per frame over `frames`, and the |Δ| across frame
    /// `switch_at`, where the cutoff changes from `w_a` to `w_b`.
    fn switching(mut step: impl FnMut(f64, f64) -> f64, w_a: f64, w_b: f64) -> (f64, f64) {
        let switch_at = 1537; // mid-cycle of the 0.5 Hz input
        let mut prev = 0.0;
        let mut normal: f64 = 0.0;
        let mut across = 0.0;
        for k in 0..switch_at + 200 {
            let t = k as f64 * DT;
            let u = 1.5 * (2.0 * PI * 0.5 * t).sin();
            let w = if k < switch_at { w_a } else { w_b };
            let y = step(u, w);
            let d = (y - prev).abs();
            if k == switch_at {
                across = d;
            } else if k > 1000 {
                normal = normal.max(d);
            }
            prev = y;
        }
        (across, normal)
    }

    #[test]
    fn cutoff_change_does_not_jump_the_outputs() {
        for &(wa, wb) in &[(2.5, 1.0), (1.0, 6.0), (6.0, 1.0)] {
            let mut ax = TranslationalAxis::default();
            let (across, normal) =
                switching(|u, w| ax.step(u, w, 1.0, Some(0.25), DT).position, wa, wb);
            assert!(
                across <= normal,
                "position: {across} across the switch, {normal} normal"
            );
            let mut lp = Lowpass2::default();
            let (across, normal) = switching(|u, w| lp.step(u, w * 2.0, 1.0, DT), wa, wb);
            assert!(
                across <= normal,
                "tilt low-pass: {across} across the switch, {normal} normal"
            );
            let mut hp = RateHighpass::default();
            let (across, normal) = switching(|u, w| hp.step(u, w * 0.5, DT).0, wa, wb);
            assert!(
                across <= normal,
                "rotational angle: {across} across the switch, {normal} normal"
            );
        }
    }

    #[test]
    fn the_switching_test_detects_a_jumping_realisation() {
        // Negative control: the controllable canonical form of the same
        // low-pass (state ξ, y = ω²·ξ₁) jumps its output when ω changes.
        let mut xi = [0.0, 0.0];
        let mut u_prev = 0.0;
        let (across, normal) = switching(
            |u, w| {
                let w = w * 2.0;
                xi = Foh2::new(w * w, 2.0 * w, 1.0, DT).step(xi, u_prev, u);
                u_prev = u;
                w * w * xi[0]
            },
            1.0,
            6.0,
        );
        assert!(
            across > 3.0 * normal,
            "canonical form jumps: {across} vs {normal}"
        );
    }
}
