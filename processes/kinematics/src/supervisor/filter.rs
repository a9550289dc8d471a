//! The per-leg limit filter: every output sample is within the hard length,
//! velocity and acceleration limits, whatever the target does; targets that
//! move within the limits pass through unchanged; steps are smoothed with a
//! jerk limit.
//!
//! Discrete time, frame `dt`: the output positions `p_k` define
//! `v_k = (p_k − p_{k−1})/dt` and `a_k = (v_k − v_{k−1})/dt`; the filter picks
//! `v_k` and the limits hold exactly for these differences:
//!
//! - `|v_k| ≤ V`, `|a_k| ≤ A` (the box `[v − A·dt, v + A·dt] ∩ [−V, V]`);
//! - `lo ≤ p_k ≤ hi`, kept by a braking condition: `v_k` must satisfy
//!   `p_{k−1} + v_k·dt + max(v_k, 0)²/(2A) ≤ hi` (and the mirror for `lo`).
//!   Since `v²/(2A)` bounds the discrete braking distance at deceleration
//!   `A`, braking at `A` always stays feasible, so the box is never empty
//!   (proof in docs/supervisor.md); the property tests check it.
//!
//! Inside that box the filter tracks the target: one-frame (deadbeat)
//! tracking when that is within the tracking limits, else a braking curve
//! towards the target `w(d) = A_b·(√((A_b/2J)² + 2d/A_b) − A_b/2J)` (the
//! relative speed from which a jerk-limited stop covers `d`), with the
//! acceleration slewed by at most `J·dt` per frame.

/// Hard limits, the same for every leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardLimits {
    /// Shortest commanded leg, m (leg minimum + margin).
    pub lo_m: f64,
    /// Longest commanded leg, m (leg maximum − margin).
    pub hi_m: f64,
    /// Velocity limit, m/s.
    pub v_mps: f64,
    /// Acceleration limit, m/s².
    pub a_mps2: f64,
    /// Jerk of the smoothing, m/s³ (soft: yields to the hard limits).
    pub j_mps3: f64,
}

/// How fast the filter closes the gap to its target (≤ the hard limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    /// Largest speed relative to the target's own motion, m/s.
    pub v_rel_mps: f64,
    /// Largest acceleration, m/s².
    pub a_mps2: f64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Some leg's output differs from its target (the filter intervened or is
    /// ramping).
    pub deviated: bool,
    /// A hard limit cut the tracking command on some leg.
    pub hard_limited: bool,
}

/// Six legs' filter state.
#[derive(Debug, Clone, PartialEq)]
pub struct LegFilter {
    dt: f64,
    /// `1/dt`.
    inv_dt: f64,
    p: [f64; 6],
    v: [f64; 6],
    a: [f64; 6],
}

/// Deviations below this are rounding, not interventions, m.
const EPS_M: f64 = 1e-9;

impl LegFilter {
    /// At rest at `p` (clamped into the hard range).
    pub fn new(p: [f64; 6], dt: f64, hard: &HardLimits) -> Self {
        let mut f = LegFilter {
            dt,
            inv_dt: 1.0 / dt,
            p,
            v: [0.0; 6],
            a: [0.0; 6],
        };
        f.reset(p, hard);
        f
    }

    /// Restart at rest at `p` (clamped into the hard range; non-finite legs
    /// keep their previous value).
    pub fn reset(&mut self, p: [f64; 6], hard: &HardLimits) {
        for (out, new) in self.p.iter_mut().zip(p) {
            if new.is_finite() {
                *out = new.clamp(hard.lo_m, hard.hi_m);
            }
        }
        self.v = [0.0; 6];
        self.a = [0.0; 6];
    }

    /// Output positions, m.
    pub fn position(&self) -> &[f64; 6] {
        &self.p
    }

    /// Output velocities, m/s.
    pub fn velocity(&self) -> &[f64; 6] {
        &self.v
    }

    /// Output accelerations, m/s².
    pub fn acceleration(&self) -> &[f64; 6] {
        &self.a
    }

    /// True when every leg is within `tol_m` of `target` and moves within
    /// `vtol_mps` of `v_ref`.
    pub fn settled(&self, target: &[f64; 6], v_ref: &[f64; 6], tol_m: f64, vtol_mps: f64) -> bool {
        (0..6).all(|i| {
            (target[i] - self.p[i]).abs() <= tol_m && (v_ref[i] - self.v[i]).abs() <= vtol_mps
        })
    }

    /// One frame towards `target` moving at `v_ref`. Non-finite targets keep
    /// the leg's position as target.
    pub fn step(
        &mut self,
        target: &[f64; 6],
        v_ref: &[f64; 6],
        track: &Tracking,
        hard: &HardLimits,
    ) -> StepReport {
        let mut report = StepReport::default();
        let k = FrameConstants::new(track, hard);
        for i in 0..6 {
            let (r, vr) = if target[i].is_finite() && v_ref[i].is_finite() {
                (
                    target[i].clamp(hard.lo_m, hard.hi_m),
                    v_ref[i].clamp(-hard.v_mps, hard.v_mps),
                )
            } else {
                (self.p[i], 0.0)
            };
            let (p, v, a, cut) = self.leg_step(i, r, vr, track, hard, &k);
            report.hard_limited |= cut;
            report.deviated |= (p - r).abs() > EPS_M;
            self.p[i] = p;
            self.v[i] = v;
            self.a[i] = a;
        }
        report
    }

    fn leg_step(
        &self,
        i: usize,
        r: f64,
        vr: f64,
        track: &Tracking,
        hard: &HardLimits,
        k: &FrameConstants,
    ) -> (f64, f64, f64, bool) {
        let dt = self.dt;
        let inv_dt = self.inv_dt;
        let (p, v, a) = (self.p[i], self.v[i], self.a[i]);
        let a_t = k.a_t;
        let j = hard.j_mps3;

        // Desired speed relative to the target's motion.
        let e_rel = r - p - vr * dt;
        let d = e_rel.abs();
        let w_curve = a_t * ((k.c * k.c + d * k.two_over_a).sqrt() - k.c);
        let w = if d * inv_dt <= w_curve {
            e_rel * inv_dt
        } else {
            e_rel.signum() * w_curve
        };
        let w = w.clamp(-track.v_rel_mps, track.v_rel_mps);
        let v_des = (vr + w).clamp(-hard.v_mps, hard.v_mps);

        // Acceleration slewed by the jerk, bounded by the tracking limit, and
        // eased off before a velocity cap (v + a·dt + a²/2J ≤ cap bounds the
        // velocity gained while the acceleration ramps down at J) so reaching
        // the cap needs no acceleration jump either.
        let a_des = (v_des - v) * inv_dt;
        let cap_hi = (vr + track.v_rel_mps).min(hard.v_mps);
        let cap_lo = (vr - track.v_rel_mps).max(-hard.v_mps);
        let ease = |room: f64| j * ((dt * dt + room.max(0.0) * k.two_over_j).sqrt() - dt);
        let a_hi = ease(cap_hi - v);
        let a_lo = -ease(v - cap_lo);
        let a_cmd = a_des
            .clamp(a - j * dt, a + j * dt)
            .clamp(-a_t, a_t)
            .clamp(a_lo, a_hi);
        let v_track = v + a_cmd * dt;

        // Hard box: acceleration, velocity, braking before the length limits.
        let (v_lo, v_hi) = self.hard_box(p, v, hard, k);
        let v_new = v_track.clamp(v_lo, v_hi);
        let cut = (v_new - v_track).abs() > 1e-12;
        let p_new = (p + v_new * dt).clamp(hard.lo_m, hard.hi_m);
        let v_out = (p_new - p) / dt;
        (p_new, v_out, (v_out - v) / dt, cut)
    }

    /// The interval of next-frame velocities that keep every hard limit.
    fn hard_box(&self, p: f64, v: f64, hard: &HardLimits, k: &FrameConstants) -> (f64, f64) {
        let dt = self.dt;
        let amax = hard.a_mps2;
        let to_hi = (hard.hi_m - p).max(0.0);
        let to_lo = (p - hard.lo_m).max(0.0);
        // Largest v with v·dt + v²/(2A) ≤ distance.
        let stop = |dist: f64| amax * ((dt * dt + dist * k.two_over_amax).sqrt() - dt);
        let hi = (v + amax * dt).min(hard.v_mps).min(stop(to_hi));
        let lo = (v - amax * dt).max(-hard.v_mps).max(-stop(to_lo));
        if lo <= hi {
            (lo, hi)
        } else {
            // Only reachable through rounding at the invariant's edge: brake.
            let b = v - v.signum() * amax * dt;
            (b, b)
        }
    }
}

/// The limits' quotients, the same for the six legs of a frame (computed
/// once instead of as divisions per leg).
struct FrameConstants {
    /// Tracking acceleration `a_t = min(tracking, hard)`, m/s².
    a_t: f64,
    /// `a_t/(2J)`, s (see [`braking_speed`]).
    c: f64,
    /// `2/a_t`, s²/m.
    two_over_a: f64,
    /// `2/J`, s³/m.
    two_over_j: f64,
    /// `2/A` of the hard limits, s²/m.
    two_over_amax: f64,
}

impl FrameConstants {
    fn new(track: &Tracking, hard: &HardLimits) -> Self {
        let a_t = track.a_mps2.min(hard.a_mps2);
        FrameConstants {
            a_t,
            c: a_t / (2.0 * hard.j_mps3),
            two_over_a: 2.0 / a_t,
            two_over_j: 2.0 / hard.j_mps3,
            two_over_amax: 2.0 / hard.a_mps2,
        }
    }
}

/// Relative speed from which a stop with deceleration `a` and jerk `j`
/// covers `d`: the root of `w²/(2a) + w·a/(2j) = d` (the leg filter inlines
/// it with its per-frame constants).
#[cfg(test)]
fn braking_speed(d: f64, a: f64, j: f64) -> f64 {
    let c = a / (2.0 * j);
    a * ((c * c + 2.0 * d / a).sqrt() - c)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const HARD: HardLimits = HardLimits {
        lo_m: 0.50,
        hi_m: 0.70,
        v_mps: 0.4,
        a_mps2: 6.0,
        j_mps3: 150.0,
    };
    const FULL: Tracking = Tracking {
        v_rel_mps: 0.4,
        a_mps2: 6.0,
    };
    const DT: f64 = 0.02;

    #[test]
    fn braking_speed_inverts_the_stopping_distance() {
        for &d in &[0.0, 1e-4, 0.01, 0.2] {
            let w = braking_speed(d, 6.0, 150.0);
            let back = w * w / 12.0 + w * 6.0 / 300.0;
            assert!((back - d).abs() < 1e-12, "{d} {w} {back}");
        }
    }

    #[test]
    fn a_smooth_in_limit_target_passes_unchanged() {
        let mut f = LegFilter::new([0.6; 6], DT, &HARD);
        let mut prev = [0.6; 6];
        let mut deviated = 0;
        for k in 1..500 {
            let t = k as f64 * DT;
            let r = [0.6 + 0.03 * (1.3 * t).sin(); 6];
            let vr: [f64; 6] = core::array::from_fn(|i| (r[i] - prev[i]) / DT);
            let rep = f.step(&r, &vr, &FULL, &HARD);
            if rep.deviated {
                deviated += 1;
            }
            prev = r;
        }
        assert_eq!(deviated, 0);
    }

    #[test]
    fn a_step_is_smoothed_and_settles_without_overshoot() {
        let mut f = LegFilter::new([0.55; 6], DT, &HARD);
        let target = [0.65; 6];
        let mut peak = 0.0f64;
        let mut prev_a = 0.0;
        let mut max_jerk = 0.0f64;
        let mut settled_at = None;
        for k in 0..300 {
            f.step(&target, &[0.0; 6], &FULL, &HARD);
            let p = f.position()[0];
            peak = peak.max(p);
            let a = f.acceleration()[0];
            max_jerk = max_jerk.max(((a - prev_a) / DT).abs());
            prev_a = a;
            assert!(f.velocity()[0].abs() <= HARD.v_mps + 1e-12);
            assert!(a.abs() <= HARD.a_mps2 + 1e-9);
            if settled_at.is_none() && f.settled(&target, &[0.0; 6], 1e-4, 1e-3) {
                settled_at = Some(k);
            }
        }
        let k = settled_at.expect("settles");
        assert!(k < 100, "settled after {k} frames");
        assert!(peak - 0.65 < 1e-3, "overshoot {}", peak - 0.65);
        assert!((f.position()[0] - 0.65).abs() < 1e-9);
        assert!(max_jerk <= HARD.j_mps3 + 1e-6, "jerk {max_jerk}");
    }

    #[test]
    fn a_target_beyond_the_range_stops_at_the_limit() {
        let mut f = LegFilter::new([0.60; 6], DT, &HARD);
        for _ in 0..300 {
            f.step(&[2.0; 6], &[0.0; 6], &FULL, &HARD);
            assert!(f.position()[0] <= HARD.hi_m);
        }
        assert!((f.position()[0] - HARD.hi_m).abs() < 1e-9);
    }
}
