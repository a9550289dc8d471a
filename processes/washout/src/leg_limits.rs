//! Per-leg limits of the workspace stage: every leg command within its
//! length range, velocity, acceleration and jerk limits, reached smoothly.
//!
//! Discrete time, frame `dt`, finite differences as the safety supervisor
//! measures them: `v_k = (p_k − p_{k−1})/dt`, `a_k = (v_k − v_{k−1})/dt`.
//! Each frame a leg moves at the target's velocity `v_r` (its last
//! difference) plus the gap `e = r − p − v_r·dt` closed in one frame, or, if
//! that is too fast, at the speed `w(|e|) = A·(√((A/2J)² + 2|e|/A) − A/2J)`
//! from which a jerk-limited stop at `A` covers the gap (so a catch-up does
//! not overshoot); a target moving within the limits passes unchanged. The
//! acceleration toward that velocity is limited to
//!
//! - the jerk `J`: `a_{k−1} ± J·dt`, and the acceleration `A`;
//! - the velocity `V`, eased: `a ≤ ε(V − v)` with
//!   `ε(room) = J·(√(dt² + 2·room/J) − dt)`, the largest acceleration from
//!   which ramping down at `J` gains at most `room` of velocity (if
//!   `a_k ≤ ε(room_k)` then `a_k − J·dt ≤ ε(room_{k+1})`: the bound can
//!   always be followed within the jerk limit);
//! - the length limits: after the step, a jerk-limited stop (deceleration
//!   ramped up at `J` to at most `A`, held, ramped back to 0) must end
//!   before the limit. The stop's distance grows with the acceleration
//!   toward the limit, so where the bound is tight the largest acceptable
//!   acceleration is found by bisection (near the limits only).
//!
//! Where the jerk bound and the others conflict (only when the target was
//! already out of reach), the others win. Unlike the supervisor's filter,
//! whose length and braking limits are hard steps, these limits are reached
//! with a bounded jerk, so the supervisor — with limits at least as loose —
//! sees a command it passes unchanged.

/// Deviations below this are rounding, not limiting, m.
const EPS_M: f64 = 1e-9;

/// Limits and state of the six legs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegLimits {
    dt: f64,
    lo: f64,
    hi: f64,
    v_max: f64,
    a_max: f64,
    j_max: f64,
    /// Quotients of the limits, computed once (divisions are slow).
    k: Quotients,
    p: [f64; 6],
    v: [f64; 6],
    a: [f64; 6],
    /// Last target, for its velocity.
    r: [f64; 6],
}

/// The limits of every leg.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bounds {
    /// Shortest length, m.
    pub lo: f64,
    /// Longest length, m.
    pub hi: f64,
    /// Fastest, m/s.
    pub v_max: f64,
    /// Largest acceleration, m/s².
    pub a_max: f64,
    /// Largest jerk, m/s³.
    pub j_max: f64,
}

impl LegLimits {
    /// Limits `b` and frame period `dt`, s; at rest at `p`.
    pub(crate) fn new(dt: f64, b: Bounds, p: [f64; 6]) -> Self {
        let Bounds {
            lo,
            hi,
            v_max,
            a_max,
            j_max,
        } = b;
        LegLimits {
            dt,
            lo,
            hi,
            v_max,
            a_max,
            j_max,
            k: Quotients {
                inv_dt: 1.0 / dt,
                inv_j: 1.0 / j_max,
                two_over_j: 2.0 / j_max,
                rest_gain: a_max * a_max / (2.0 * j_max),
                inv_2a: 1.0 / (2.0 * a_max),
                c: a_max / (2.0 * j_max),
                two_over_a: 2.0 / a_max,
            },
            p,
            v: [0.0; 6],
            a: [0.0; 6],
            r: p,
        }
    }

    /// At rest at `p`.
    pub(crate) fn reset(&mut self, p: [f64; 6]) {
        self.p = p;
        self.v = [0.0; 6];
        self.a = [0.0; 6];
        self.r = p;
    }

    /// Take over the motion state (legs, velocities, accelerations, last
    /// target) of `previous`; the limits stay this one's.
    pub(crate) fn continue_from(&mut self, previous: &LegLimits) {
        self.p = previous.p;
        self.v = previous.v;
        self.a = previous.a;
        self.r = previous.r;
    }

    /// The legs after the last step, m.
    pub(crate) fn position(&self) -> &[f64; 6] {
        &self.p
    }

    /// ε(room): largest acceleration from which ramping down at the jerk
    /// limit gains at most `room` of velocity; `room/dt` below 0 (back).
    fn ease(&self, room: f64) -> f64 {
        if room >= 0.0 {
            let j = self.j_max;
            j * ((self.dt * self.dt + room * self.k.two_over_j).sqrt() - self.dt)
        } else {
            room * self.k.inv_dt
        }
    }

    /// Room a leg at rest needs before a limit so that the length bound
    /// never acts on it (the stop's upper bound from rest), m.
    pub(crate) fn rest_stop_m(&self) -> f64 {
        self.stop_distance(0.0, 0.0)
    }

    /// Speed from which a jerk-limited stop at `A` covers `d` ≥ 0.
    fn braking_speed(&self, d: f64) -> f64 {
        let (a, c) = (self.a_max, self.k.c);
        a * ((c * c + d * self.k.two_over_a).sqrt() - c)
    }

    /// Distance a jerk-limited stop needs from velocity `v` ≥ 0 and
    /// acceleration `a` toward a limit: the deceleration ramps up at J to at
    /// most A and is held; the ramp back to 0 at the end is covered by
    /// stopping from `v + A²/2J` instead (an upper bound).
    fn stop_distance(&self, v: f64, a: f64) -> f64 {
        let (jm, am) = (self.j_max, self.a_max);
        let k = &self.k;
        let v = v.max(0.0) + k.rest_gain;
        // Phase 1: a → −A at −J, until t1, unless the leg stops before.
        let t1 = ((a + am) * k.inv_j).max(0.0);
        let v1 = v + a * t1 - 0.5 * jm * t1 * t1;
        if v1 <= 0.0 {
            let t = (a + (a * a + 2.0 * jm * v).sqrt()) * k.inv_j;
            return v * t + 0.5 * a * t * t - jm * t * t * t * (1.0 / 6.0);
        }
        let d1 = v * t1 + 0.5 * a * t1 * t1 - jm * t1 * t1 * t1 * (1.0 / 6.0);
        d1 + v1 * v1 * k.inv_2a
    }

    /// Largest acceleration in `[lo, hi]` after which a stop toward the
    /// limit `room` away (along the direction `s` = ±1) still fits; `lo`
    /// if none does.
    fn length_bound(&self, p_room: f64, v: f64, s: f64, lo: f64, hi: f64) -> f64 {
        let dt = self.dt;
        // Along the direction toward the limit: velocity s·v, acceleration s·a.
        let fits = |a: f64| {
            let v_new = v + a * dt;
            let moved = s * v_new * dt;
            moved + self.stop_distance(s * v_new, s * a) <= p_room
        };
        // In terms of the acceleration toward the limit (s·a), the bound is
        // an upper one: search the signed interval accordingly.
        let (mut good, mut bad) = if s > 0.0 { (lo, hi) } else { (hi, lo) };
        if fits(bad) {
            return bad;
        }
        if !fits(good) {
            return good;
        }
        for _ in 0..30 {
            let mid = 0.5 * (good + bad);
            if fits(mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        good
    }

    /// One frame toward `target`; true when some leg could not follow it.
    pub(crate) fn step(&mut self, target: &[f64; 6]) -> bool {
        let dt = self.dt;
        let mut deviated = false;
        for i in 0..6 {
            let (p, v, a) = (self.p[i], self.v[i], self.a[i]);
            let r = if target[i].is_finite() { target[i] } else { p };
            let inv_dt = self.k.inv_dt;
            let v_r = ((r - self.r[i]) * inv_dt).clamp(-self.v_max, self.v_max);
            self.r[i] = r;
            let e = r - p - v_r * dt;
            let w_gap = self.braking_speed(e.abs());
            let w = if e.abs() * inv_dt <= w_gap {
                e * inv_dt
            } else {
                e.signum() * w_gap
            };
            let a_des = (v_r + w - v) * inv_dt;
            // Safety bounds: acceleration, velocity and length, eased.
            let safe_hi = self.a_max.min(self.ease(self.v_max - v));
            let safe_lo = (-self.a_max).max(-self.ease(self.v_max + v));
            let (mut lo, mut hi) = (
                safe_lo.max(a - self.j_max * dt),
                safe_hi.min(a + self.j_max * dt),
            );
            if lo > hi {
                (lo, hi) = (safe_lo, safe_hi.max(safe_lo));
            }
            // The length limits, where the stop toward them is tight.
            let hi = self.length_bound(self.hi - p, v, 1.0, lo, hi);
            let lo = self.length_bound(p - self.lo, v, -1.0, lo, hi).min(hi);
            let a_new = a_des.clamp(lo, hi);
            let v_new = v + a_new * dt;
            let p_new = (p + v_new * dt).clamp(self.lo, self.hi);
            let v_out = (p_new - p) / dt;
            deviated |= (p_new - r).abs() > EPS_M;
            self.p[i] = p_new;
            self.a[i] = (v_out - v) / dt;
            self.v[i] = v_out;
        }
        deviated
    }
}

/// The limits' quotients [`LegLimits`] uses every frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quotients {
    /// `1/dt`, 1/s.
    inv_dt: f64,
    /// `1/J`.
    inv_j: f64,
    /// `2/J`.
    two_over_j: f64,
    /// `A²/2J`: the velocity a stop from rest is padded with, m/s.
    rest_gain: f64,
    /// `1/(2A)`.
    inv_2a: f64,
    /// `A/(2J)`, s.
    c: f64,
    /// `2/A`.
    two_over_a: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const DT: f64 = 0.02;

    fn limits() -> LegLimits {
        let b = Bounds {
            lo: 0.568,
            hi: 0.772,
            v_max: 0.36,
            a_max: 5.4,
            j_max: 135.0,
        };
        LegLimits::new(DT, b, [0.67; 6])
    }

    #[test]
    fn a_target_within_the_limits_passes_unchanged() {
        let mut l = limits();
        for k in 1..500 {
            let t = f64::from(k) * DT;
            let r = [0.67 + 0.03 * (1.3 * t).sin(); 6];
            assert!(!l.step(&r), "frame {k}");
            assert!((l.position()[0] - r[0]).abs() < 1e-12);
        }
    }

    proptest! {
        /// Whatever the targets (jumps anywhere, far outside the range):
        /// length, velocity, acceleration and jerk of the output stay within
        /// the limits (the easing's discretization may pass them by 2 %).
        #[test]
        fn any_target_sequence_keeps_every_limit(
            targets in proptest::collection::vec((0.3f64..1.0, 1usize..60), 1..20),
        ) {
            let mut l = limits();
            let (mut p0, mut v0, mut a0) = (0.67, 0.0, 0.0);
            for (r, n) in targets {
                for _ in 0..n {
                    l.step(&[r; 6]);
                    let p = l.position()[0];
                    let v = (p - p0) / DT;
                    let a = (v - v0) / DT;
                    let j = (a - a0) / DT;
                    prop_assert!((0.568 - 1e-12..=0.772 + 1e-12).contains(&p), "p {}", p);
                    prop_assert!(v.abs() <= 0.36 * 1.02, "v {}", v);
                    prop_assert!(a.abs() <= 5.4 * 1.02, "a {}", a);
                    prop_assert!(j.abs() <= 135.0 * 1.02, "j {}", j);
                    (p0, v0, a0) = (p, v, a);
                }
            }
        }
    }
}
