//! Workspace margins of the current commanded pose, in closed form.
//!
//! The margin of an axis is the smaller of its two sides' normalised
//! distances: from the pose to the leg-limit boundary along `+e_k`, divided
//! by the single-axis limit from neutral on that side
//! ([`StewartPlatform::single_axis_limits`]), and the same along `−e_k`,
//! each clamped to 1; 1 = as far as at neutral, 0 = at the limit. Both sides
//! are always measured, so the margin is continuous in the pose (taking only
//! the side the pose is on jumps when a coordinate crosses 0 while other
//! axes are displaced, because the two sides then differ). Because the
//! distances are measured from the current pose, a stroke shrinks when the
//! axes are coupled (the paper's §5.1 remark).
//!
//! Instead of bisection, each leg's crossing is solved exactly
//! ([`crate::crossings`]):
//!
//! - translation `s` along axis `e`: `|l₀ + s·e|² = L²` is a quadratic in
//!   `s` (`s² + 2(l₀·e)s + |l₀|² − L² = 0`), solved without a division;
//! - rotation `s` of one Euler angle: the leg is `q + G·R_e(s)·v` with `G`
//!   the rotations outside the moved one and `v` the joint rotated by the
//!   ones inside, so `|l(s)|² = α + β·cos s + σ·sin s`; with
//!   `τ = tan(s/2)` that is the quadratic `(α−β−L²)τ² + 2στ + (α+β−L²) = 0`
//!   and, `s ↦ τ` being monotonic on `(−π, π)`, only the nearest root needs
//!   an `atan`.
//!
//! The `−e_k` side is the same quadratic with `τ → −τ`, so one pair of roots
//! serves both sides. `L` is `leg_min` or `leg_max`; the distance is the
//! smallest positive crossing over the six legs, searched only up to the
//! single-axis limit (beyond it the side's margin is 1). A leg whose length
//! cannot reach a limit within that search (a cheap bound on `|l|²`) is
//! not solved for that limit. The result equals
//! [`StewartPlatform::distance_to_boundary`] (tested) at a fraction of its
//! cost.

use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use nalgebra::{Matrix3, Vector3};

use crate::crossings::{first_roots_before, sinusoid, translation_crossings};
use crate::euler::{inv, rotate, EulerTrig};

/// Closed-form margin calculator for one platform.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Margins {
    base: [Vector3<f64>; 6],
    platform: [Vector3<f64>; 6],
    /// `|p_i|²` of each platform joint.
    platform2: [f64; 6],
    neutral_height_m: f64,
    leg_min2: f64,
    leg_max2: f64,
    /// Single-axis limits `[axis][0 = positive, 1 = negative]`.
    limits: [[f64; 2]; 6],
    /// The search of the margins: a crossing beyond the single-axis limits
    /// is margin 1.
    capped: Search,
}

/// Where [`Margins`] looks for crossings.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Search {
    /// Start (and upper bound) of each side's distance: m for translations,
    /// `tan(s/2)` for rotations.
    caps: [[f64; 2]; 6],
    /// Per rotation axis, with `c` its larger cap angle:
    /// `(1 − cos c, sin c)` (`sin → 1` beyond π/2). Over `|s| ≤ c`,
    /// `|l(s)|² − |l(0)|² = β(cos s − 1) + 2γ·sin s` stays within
    /// `±(|β|·(1 − cos c) + |2γ|·sin c)`, so a leg whose length cannot leave
    /// its limits in that swing is skipped for that axis.
    swing: [(f64, f64); 3],
}

impl Search {
    /// No caps: every crossing within ±π rad.
    #[cfg(test)]
    const UNCAPPED: Search = Search {
        caps: [[f64::INFINITY; 2]; 6],
        swing: [(2.0, 1.0); 3],
    };

    /// Capped at the single-axis `limits` (`[axis][side]`, m and rad).
    fn capped(limits: &[[f64; 2]; 6]) -> Search {
        use std::f64::consts::{FRAC_PI_2, PI};
        let mut caps = *limits;
        let mut swing = [(0.0, 0.0); 3];
        for j in 0..3 {
            let [pos, neg] = limits[3 + j];
            for side in 0..2 {
                let c = limits[3 + j][side];
                caps[3 + j][side] = if c < PI {
                    (c / 2.0).tan()
                } else {
                    f64::INFINITY
                };
            }
            let c = pos.max(neg).min(PI);
            swing[j] = (1.0 - c.cos(), if c < FRAC_PI_2 { c.sin() } else { 1.0 });
        }
        Search { caps, swing }
    }
}

impl Margins {
    /// Take the joint layout, leg limits and single-axis limits of `rig`.
    pub fn new(rig: &StewartPlatform) -> Self {
        let l = rig.single_axis_limits();
        let mut limits = [[0.0; 2]; 6];
        for k in 0..6 {
            limits[k] = [l.positive[k], l.negative[k]];
        }
        let platform = *rig.platform_joints_m();
        Margins {
            capped: Search::capped(&limits),
            base: *rig.base_joints_m(),
            platform2: platform.map(|p| p.norm_squared()),
            platform,
            neutral_height_m: rig.neutral_height_m(),
            leg_min2: rig.leg_min_m() * rig.leg_min_m(),
            leg_max2: rig.leg_max_m() * rig.leg_max_m(),
            limits,
        }
    }

    /// Distance to the boundary from `pose` along `+e_k` (`[k][0]`) and
    /// `−e_k` (`[k][1]`) for every axis `k` (m or rad; ∞ when no leg limit
    /// is crossed within ±π rad; 0 when `pose` is not strictly inside).
    #[cfg(test)]
    pub fn distances(&self, pose: &Pose) -> [[f64; 2]; 6] {
        let mut d = self.raw_distances(pose, &EulerTrig::of(pose), &Search::UNCAPPED);
        for row in d.iter_mut().skip(3) {
            for s in row.iter_mut().filter(|s| s.is_finite()) {
                *s = 2.0 * s.atan();
            }
        }
        d
    }

    /// Distances along `±e_k` within `search` (never above its caps):
    /// metres for translations, `tan(s/2)` for rotations; all 0 when `pose`
    /// is not strictly inside.
    fn raw_distances(&self, pose: &Pose, trig: &EulerTrig, search: &Search) -> [[f64; 2]; 6] {
        let mut best = search.caps;
        let a = pose.to_array();
        if !a.iter().all(|v| v.is_finite()) {
            return [[0.0; 2]; 6];
        }
        let origin = Vector3::new(a[0], a[1], self.neutral_height_m + a[2]);
        for i in 0..6 {
            let q = origin - self.base[i];
            // v_roll = Rx·p, v_pitch = Ry·Rx·p, v_yaw = R·p.
            let v_roll = rotate::<0>(trig.roll, &self.platform[i]);
            let v_pitch = rotate::<1>(trig.pitch, &v_roll);
            let v_yaw = rotate::<2>(trig.yaw, &v_pitch);
            let l0 = q + v_yaw;
            let len2 = l0.norm_squared();
            if !(len2 > self.leg_min2 && len2 < self.leg_max2) {
                return [[0.0; 2]; 6];
            }
            // Translation: s² + 2(±l0_k)s + (|l0|² − L²) = 0.
            for k in 0..3 {
                translation_crossings(
                    l0[k],
                    len2 - self.leg_max2,
                    len2 - self.leg_min2,
                    search.caps[k][0].max(search.caps[k][1]),
                    &mut best[k],
                );
            }
            // Rotation: l(s) = q + G·R_e(s)·v, w = Gᵀ·q.
            let q2v2 = q.norm_squared() + self.platform2[i];
            let w_pitch = rotate::<2>(inv(trig.yaw), &q);
            let w_roll = rotate::<1>(inv(trig.pitch), &w_pitch);
            let sinusoids = [
                sinusoid::<0>(q2v2, &w_roll, &v_roll),
                sinusoid::<1>(q2v2, &w_pitch, &v_pitch),
                sinusoid::<2>(q2v2, &q, &v_yaw),
            ];
            for (j, (alpha, beta, sin_coef)) in sinusoids.into_iter().enumerate() {
                let (c1, c2) = search.swing[j];
                let swing = beta.abs() * c1 + sin_coef.abs() * c2;
                // (α−β−L²)τ² + 2·(2γ)·τ + (α+β−L²) = 0 with τ = tan(s/2),
                // 2γ the sin s coefficient of |l|²; −s is τ → −τ. Only a
                // limit the swing can reach is solved for.
                let mut solve = |t: f64| {
                    first_roots_before(
                        alpha - beta - t,
                        sin_coef,
                        alpha + beta - t,
                        &mut best[3 + j],
                    );
                };
                if len2 - swing <= self.leg_min2 {
                    solve(self.leg_min2);
                }
                if len2 + swing >= self.leg_max2 {
                    solve(self.leg_max2);
                }
            }
        }
        best
    }

    /// Normalised margins `[x, y, z, roll, pitch, yaw]` in `[0, 1]`.
    #[cfg(test)]
    pub fn normalised(&self, pose: &Pose) -> [f64; 6] {
        self.normalised_and_rotation(pose).0
    }

    /// Normalised margins and the pose's rotation `R = Rz·Ry·Rx` (from the
    /// sines and cosines computed on the way, so the caller need not
    /// evaluate the trigonometry twice).
    pub fn normalised_and_rotation(&self, pose: &Pose) -> ([f64; 6], Matrix3<f64>) {
        let trig = EulerTrig::of(pose);
        (self.normalised_with(pose, &trig), trig.matrix())
    }

    /// Normalised margins of `pose`, whose sines and cosines are `trig`.
    pub(crate) fn normalised_with(&self, pose: &Pose, trig: &EulerTrig) -> [f64; 6] {
        let d = self.raw_distances(pose, trig, &self.capped);
        let mut m = [1.0f64; 6];
        for k in 0..6 {
            for side in 0..2 {
                let (lim, cap, x) = (self.limits[k][side], self.capped.caps[k][side], d[k][side]);
                // At the cap the side is as far as at neutral (1): only a
                // nearer crossing needs converting (one atan for rotations).
                let r = if lim <= 0.0 {
                    0.0
                } else if x < cap {
                    (if k < 3 { x } else { 2.0 * x.atan() }) / lim
                } else {
                    1.0
                };
                m[k] = m[k].min(r);
            }
            m[k] = m[k].clamp(0.0, 1.0);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexacue_common::config::kinematics::KinematicsConfig;
    use proptest::prelude::*;

    fn rig() -> StewartPlatform {
        StewartPlatform::new(&KinematicsConfig::default()).expect("default geometry")
    }

    /// `distance_to_boundary` stops at the Euler-angle cap.
    const MAX_ANGLE: f64 = 60.0 * std::f64::consts::PI / 180.0;

    fn compare(rig: &StewartPlatform, m: &Margins, pose: &Pose) -> Result<(), String> {
        let d = m.distances(pose);
        let a = pose.to_array();
        for k in 0..6 {
            for (side, sigma) in [(0, 1.0), (1, -1.0)] {
                let mut dir = [0.0; 6];
                dir[k] = sigma;
                let want = rig.distance_to_boundary(pose, &dir);
                let mut got = d[k][side];
                if k >= 3 {
                    got = got.min(MAX_ANGLE - sigma * a[k]);
                }
                if (got - want).abs() > 1e-6 {
                    return Err(format!(
                        "axis {k} side {sigma}: closed form {got}, bisection {want} at {pose:?}"
                    ));
                }
            }
        }
        Ok(())
    }

    #[test]
    fn neutral_distances_equal_single_axis_limits() {
        let r = rig();
        let m = Margins::new(&r);
        compare(&r, &m, &Pose::NEUTRAL).expect("agrees at neutral");
        assert_eq!(
            m.normalised(&Pose::NEUTRAL).map(|v| (v * 1e6).round()),
            [1e6; 6]
        );
    }

    /// Each side's normalised distance `[+, −]` of every axis, uncapped
    /// search, each clamped to 1.
    fn sides(m: &Margins, pose: &Pose) -> [[f64; 2]; 6] {
        let d = m.distances(pose);
        let mut out = [[0.0; 2]; 6];
        for k in 0..6 {
            for side in 0..2 {
                out[k][side] = (d[k][side] / m.limits[k][side]).min(1.0);
            }
        }
        out
    }

    #[test]
    fn rotation_on_the_way_is_the_pose_rotation() {
        let m = Margins::new(&rig());
        let pose = Pose {
            roll_rad: 0.1,
            pitch_rad: -0.2,
            yaw_rad: 0.3,
            ..Pose::NEUTRAL
        };
        let (_, r) = m.normalised_and_rotation(&pose);
        assert!((r - pose.rotation().matrix()).norm() < 1e-15);
    }

    #[test]
    fn unreachable_pose_has_zero_margin() {
        let r = rig();
        let m = Margins::new(&r);
        let lim = r.single_axis_limits();
        let pose = Pose {
            z_m: lim.positive[2] * 1.01,
            ..Pose::NEUTRAL
        };
        assert_eq!(m.normalised(&pose), [0.0; 6]);
        let nan = Pose {
            x_m: f64::NAN,
            ..Pose::NEUTRAL
        };
        assert_eq!(m.normalised(&nan), [0.0; 6]);
    }

    #[test]
    fn margin_is_the_nearer_side_and_shrinks_with_coupling() {
        let r = rig();
        let m = Margins::new(&r);
        let lim = r.single_axis_limits();
        // Half-way along +x: the rest of the +x stroke is the other half
        // (the limit itself comes from a 1 nm bisection); the −x side is
        // beyond its single-axis limit (1).
        let half = Pose {
            x_m: 0.5 * lim.positive[0],
            ..Pose::NEUTRAL
        };
        let mh = m.normalised(&half);
        assert!((mh[0] - 0.5).abs() < 1e-6, "pure +x half stroke: {}", mh[0]);
        assert_eq!(sides(&m, &half)[0][1], 1.0);
        // A roll of 10° leaves less heave stroke than at zero roll.
        let rolled = Pose {
            roll_rad: 10f64.to_radians(),
            ..Pose::NEUTRAL
        };
        let mr = m.normalised(&rolled);
        assert!(mr[2] < 0.95, "heave margin with 10° roll: {}", mr[2]);
    }

    /// Regression (the figure6 ride, t = 24.20 s and 17.84 s): with other
    /// axes displaced the two sides of an axis differ, and a margin that
    /// measured only the side the pose is on jumped as the coordinate
    /// crossed 0 (DL_x 0.478 → 0.784, AL_pitch 0.93 → 0.57). Sweeping each
    /// coordinate through 0 in 10 µm / 10 µrad steps, every step must change
    /// the margin by no more than the step over the single-axis limit (the
    /// margin's slope along its own axis is 1/L).
    #[test]
    fn margins_are_continuous_across_zero_with_other_axes_displaced() {
        let m = Margins::new(&rig());
        let deg = |d: f64| d.to_radians();
        let x_case = Pose {
            y_m: 0.1,
            yaw_rad: deg(10.0),
            ..Pose::NEUTRAL
        };
        let pitch_case = Pose {
            roll_rad: deg(4.0),
            yaw_rad: deg(8.0),
            ..Pose::NEUTRAL
        };
        let all_axes = Pose {
            x_m: 0.04,
            y_m: 0.08,
            z_m: 0.02,
            roll_rad: deg(4.0),
            pitch_rad: deg(3.0),
            yaw_rad: deg(10.0),
        };
        // The ride's poses at t = 24.20 s and 17.84 s (default config).
        let ride_x = Pose {
            y_m: 0.00966,
            z_m: 0.00023,
            roll_rad: 0.0734,
            pitch_rad: -0.00112,
            yaw_rad: 0.1421,
            ..Pose::NEUTRAL
        };
        let ride_pitch = Pose {
            x_m: -0.00502,
            y_m: 0.0631,
            z_m: 0.00121,
            roll_rad: 0.01363,
            yaw_rad: 0.1171,
            ..Pose::NEUTRAL
        };
        let named = [(0, x_case), (4, pitch_case), (0, ride_x), (4, ride_pitch)];
        let mut cases = named.to_vec();
        cases.extend((0..6).map(|k| (k, all_axes)));
        for (k, base) in cases {
            let at = |v: f64| {
                let mut a = base.to_array();
                a[k] = v;
                Pose::from_array(a)
            };
            let (step, n) = (1e-5, 200);
            let lim_min = m.limits[k][0].min(m.limits[k][1]);
            let mut prev = m.normalised(&at(-0.5 * step * n as f64))[k];
            for i in 1..=n {
                let v = (i as f64 - 0.5 * n as f64) * step;
                let cur = m.normalised(&at(v))[k];
                assert!(
                    (cur - prev).abs() <= 1.01 * step / lim_min,
                    "axis {k} at {v:+e}: margin {prev} → {cur} in one {step:e} step, pose {base:?}"
                );
                prev = cur;
            }
        }
        // The named cases really have lopsided sides: the old one-side
        // margin would jump there by |+ − −|, far more than the sweep allows.
        for (k, base) in named {
            let s = sides(&m, &base)[k];
            let allowed = 1.01 * 1e-5 / m.limits[k][0].min(m.limits[k][1]);
            println!("axis {k}: sides {s:?} at {base:?}");
            assert!(
                (s[0] - s[1]).abs() > 100.0 * allowed,
                "axis {k}: sides {s:?} too alike to show the jump"
            );
        }
    }

    fn reachable_pose() -> impl Strategy<Value = Pose> {
        (
            -0.12f64..0.12,
            -0.12f64..0.12,
            -0.08f64..0.1,
            -0.3f64..0.3,
            -0.3f64..0.3,
            -0.5f64..0.5,
        )
            .prop_map(|(x, y, z, roll, pitch, yaw)| Pose {
                x_m: x,
                y_m: y,
                z_m: z,
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: yaw,
            })
            .prop_filter("reachable", |p| rig().is_reachable(p))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        #[test]
        fn closed_form_equals_bisection(pose in reachable_pose()) {
            let r = rig();
            let m = Margins::new(&r);
            if let Err(e) = compare(&r, &m, &pose) {
                prop_assert!(false, "{}", e);
            }
        }

        #[test]
        fn margin_is_the_smaller_side_and_pruning_changes_nothing(pose in reachable_pose()) {
            let m = Margins::new(&rig());
            let got = m.normalised(&pose);
            let s = sides(&m, &pose);
            for k in 0..6 {
                let want = s[k][0].min(s[k][1]);
                prop_assert!((0.0..=1.0).contains(&got[k]));
                prop_assert!((got[k] - want).abs() < 1e-12, "axis {k}: {} vs {}", got[k], want);
            }
        }
    }
}
