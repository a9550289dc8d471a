//! The washout's last stage: keep the commanded pose inside the workspace
//! and within the leg limits of the safety supervisor (`[washout.workspace]`).
//!
//! Behind the filters and the fuzzy tuner (the first line, which raises the
//! cutoffs as the margins run out), two steps:
//!
//! 1. **Scale toward neutral.** The leg use of the filters' pose — per leg
//!    `e_i = (l_i − l_n)/room_i`, `room_i` the stroke left on that side of
//!    the neutral length `l_n` less the margin and the few millimetres a
//!    leg at rest needs to stop (so that step 2 does not act on a leg held
//!    near its limit), combined into the smooth
//!    maximum `U = (Σ e_i¹⁶)^(1/16)` (≥ max |e_i|, ≤ 1.12·max) — passes
//!    unchanged up to the knee `k`. Above it, the pose is scaled by `s` so
//!    that its use is `k + (1 − k)·tanh((U − k)/(1 − k))`: continuous and
//!    smooth in the pose (no state, no lag), equal to U at the knee with
//!    slope 1, and below 1 however far the filters go. `s` comes from three
//!    fixed-point steps `s ← s·target/U(s·pose)` (U is nearly linear in s).
//! 2. **Leg limits.** The scaled pose's legs go through [`LegLimits`] with
//!    this stage's limits, tighter than the supervisor's: length (margin),
//!    velocity, acceleration, jerk, each reached with a bounded jerk. A leg
//!    command that moves within them passes unchanged; otherwise the legs are
//!    limited and the pose is the forward kinematics of the limited legs
//!    (exact to 1e-12 m). The supervisor's filter then passes every command
//!    unchanged (docs/washout.md).

use hexacue_common::config::workspace::WorkspaceConfig;
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use nalgebra::Matrix3;

use crate::leg_limits::{Bounds, LegLimits};

/// Fixed-point steps of the scale.
const SCALE_STEPS: usize = 3;

/// What the stage did this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspaceReport {
    /// Leg use of the filters' pose, smooth maximum over the legs (1 = a leg
    /// at its limit less the margin).
    pub usage: f64,
    /// Scale toward neutral applied (1 = none).
    pub scale: f64,
    /// The leg limits braked the command (the pose is the forward
    /// kinematics of the limited legs).
    pub limited: bool,
}

impl Default for WorkspaceReport {
    fn default() -> Self {
        WorkspaceReport {
            usage: 0.0,
            scale: 1.0,
            limited: false,
        }
    }
}

/// The stage's configuration and state.
#[derive(Debug, Clone)]
pub(crate) struct WorkspaceStage {
    enabled: bool,
    platform: StewartPlatform,
    knee: f64,
    neutral_m: f64,
    /// 1/room above and below the neutral length, 1/m.
    inv_room: [f64; 2],
    limits: LegLimits,
    last: Pose,
    /// The limits and the length range out of the braking zone, for the
    /// model-predictive plan.
    bounds: Bounds,
    zone_lo: f64,
    zone_hi: f64,
    /// Frames in which the leg limits acted, and forward kinematics failures.
    pub limited_frames: u64,
    pub fk_failures: u64,
}

impl WorkspaceStage {
    /// For `platform` from a validated config; frame period `dt_s`.
    pub(crate) fn new(cfg: &WorkspaceConfig, platform: StewartPlatform, dt_s: f64) -> Self {
        let neutral_m = platform.neutral_leg_length_m();
        let lo = platform.leg_min_m() + cfg.leg_margin_m;
        let hi = platform.leg_max_m() - cfg.leg_margin_m;
        let legs = platform.inverse(&Pose::NEUTRAL);
        let bounds = Bounds {
            lo,
            hi,
            v_max: cfg.leg_velocity_max_mps,
            a_max: cfg.leg_acceleration_max_mps2,
            j_max: cfg.leg_jerk_max_mps3,
        };
        let limits = LegLimits::new(dt_s, bounds, legs);
        let kept = bounds;
        // The scaled pose keeps out of the zone where a leg at rest would
        // already be braked: 1 mm more than a stop from rest needs.
        let zone = limits.rest_stop_m() + 0.001;
        let (lo, hi) = (lo + zone, hi - zone);
        WorkspaceStage {
            enabled: cfg.enabled,
            knee: cfg.knee,
            neutral_m,
            inv_room: [
                1.0 / (hi - neutral_m).max(1e-9),
                1.0 / (neutral_m - lo).max(1e-9),
            ],
            limits,
            last: Pose::NEUTRAL,
            bounds: kept,
            zone_lo: lo,
            zone_hi: hi,
            platform,
            limited_frames: 0,
            fk_failures: 0,
        }
    }

    /// Back to neutral at rest.
    pub(crate) fn reset(&mut self) {
        self.limits.reset(self.platform.inverse(&Pose::NEUTRAL));
        self.last = Pose::NEUTRAL;
    }

    /// Carry on from `previous` (same platform and frame period): the leg
    /// limits' state and the last pose, so that a live parameter change
    /// neither brakes the legs from neutral nor jumps.
    pub(crate) fn continue_from(&mut self, previous: &WorkspaceStage) {
        self.limits.continue_from(&previous.limits);
        self.last = previous.last;
    }

    /// Smooth maximum of the legs' use of their room.
    fn usage(&self, legs: &[f64; 6]) -> f64 {
        let mut sum = 0.0;
        for l in legs {
            let d = l - self.neutral_m;
            let e = d * if d >= 0.0 {
                self.inv_room[0]
            } else {
                self.inv_room[1]
            };
            let e2 = e * e;
            let e4 = e2 * e2;
            let e8 = e4 * e4;
            sum += e8 * e8;
        }
        sum.sqrt().sqrt().sqrt().sqrt()
    }

    /// The model-predictive plan's limits: `fraction` of the room from the
    /// neutral length to the ends of the range out of the braking zone, and
    /// of the velocity, acceleration and jerk limits.
    pub(crate) fn plan_limits(&self, fraction: f64) -> crate::mpc::PlanLimits {
        let n = self.neutral_m;
        crate::mpc::PlanLimits {
            lo: n - fraction * (n - self.zone_lo),
            hi: n + fraction * (self.zone_hi - n),
            v: fraction * self.bounds.v_max,
            a: fraction * self.bounds.a_max,
            j: fraction * self.bounds.j_max,
        }
    }

    /// The commanded pose for the filters' pose `raw`.
    /// `raw_rot` is `raw`'s rotation matrix (the caller has it already).
    pub(crate) fn step(&mut self, raw: &Pose, raw_rot: &Matrix3<f64>) -> (Pose, WorkspaceReport) {
        self.step_with(raw, raw_rot, true)
    }

    /// [`Self::step`] without the scaling toward neutral (the
    /// model-predictive plan keeps to the leg limits itself; the leg limits
    /// stay as the last safety stage).
    pub(crate) fn step_unscaled(
        &mut self,
        raw: &Pose,
        raw_rot: &Matrix3<f64>,
    ) -> (Pose, WorkspaceReport) {
        self.step_with(raw, raw_rot, false)
    }

    fn step_with(
        &mut self,
        raw: &Pose,
        raw_rot: &Matrix3<f64>,
        scale_toward_neutral: bool,
    ) -> (Pose, WorkspaceReport) {
        if !self.enabled {
            return (*raw, WorkspaceReport::default());
        }
        let mut legs = self.platform.inverse_with_rotation(raw, raw_rot);
        let usage = self.usage(&legs);
        let mut pose = *raw;
        let mut scale = 1.0;
        if scale_toward_neutral && usage > self.knee && usage.is_finite() {
            let span = 1.0 - self.knee;
            let target = self.knee + span * ((usage - self.knee) / span).tanh();
            let mut got = usage;
            for _ in 0..SCALE_STEPS {
                scale *= target / got;
                pose = scaled(raw, scale);
                legs = self.platform.inverse(&pose);
                got = self.usage(&legs);
                if got.is_nan() || got <= 0.0 {
                    break;
                }
            }
        }
        let limited = self.limits.step(&legs);
        if limited {
            self.limited_frames += 1;
            match self.platform.forward(self.limits.position(), &pose) {
                Ok(p) => pose = p,
                Err(_) => {
                    // Not seen: the filtered legs are within a frame's motion
                    // of the last pose. Keep the last pose.
                    self.fk_failures += 1;
                    pose = self.last;
                }
            }
        }
        self.last = pose;
        (
            pose,
            WorkspaceReport {
                usage,
                scale,
                limited,
            },
        )
    }
}

/// `pose` scaled toward neutral by `s`.
fn scaled(pose: &Pose, s: f64) -> Pose {
    Pose::from_array(pose.to_array().map(|v| v * s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexacue_common::config::kinematics::KinematicsConfig;

    fn stage() -> WorkspaceStage {
        let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("rig");
        WorkspaceStage::new(&WorkspaceConfig::default(), rig, 0.02)
    }

    #[test]
    fn below_the_knee_the_pose_passes_bit_for_bit() {
        let mut s = stage();
        let p = Pose {
            x_m: 0.02,
            roll_rad: 0.03,
            ..Pose::NEUTRAL
        };
        // Approach slowly so that the leg limits do not act.
        for k in 0..=100 {
            let f = f64::from(k) / 100.0;
            let raw = scaled(&p, f);
            let (out, rep) = s.step(&raw, raw.rotation().matrix());
            assert_eq!(out, raw);
            assert_eq!(rep.scale, 1.0);
            assert!(!rep.limited);
        }
    }

    #[test]
    fn far_outside_the_pose_is_scaled_inside_continuously() {
        // Poses from neutral to 3× past the yaw limit, slowly: the use of the
        // output grows smoothly and stays below 1; the scale is continuous.
        let mut s = stage();
        let mut last_scale = 1.0;
        let mut last_use: f64 = 0.0;
        for k in 0..=3000 {
            let yaw = 1.2 * f64::from(k) / 3000.0;
            let raw = Pose {
                yaw_rad: yaw,
                y_m: 0.1 * yaw,
                ..Pose::NEUTRAL
            };
            let (out, rep) = s.step(&raw, raw.rotation().matrix());
            let u = s.usage(&s.platform.inverse(&out));
            assert!(u < 1.0, "yaw {yaw}: use {u}");
            assert!(u >= last_use - 1e-6, "monotone: {last_use} → {u}");
            assert!((rep.scale - last_scale).abs() < 2e-3, "continuous at {yaw}");
            assert!(!rep.limited, "slow motion is within the leg limits");
            last_scale = rep.scale;
            last_use = u;
        }
        assert!(last_use > 0.95, "{last_use}");
    }

    #[test]
    fn a_jump_is_braked_within_the_leg_limits() {
        let mut s = stage();
        let far = Pose {
            x_m: 0.15,
            ..Pose::NEUTRAL
        };
        let rig = s.platform.clone();
        let mut prev = rig.inverse(&Pose::NEUTRAL);
        let mut prev_v = [0.0; 6];
        let mut limited = 0;
        for _ in 0..200 {
            let (out, rep) = s.step(&far, far.rotation().matrix());
            limited += u64::from(rep.limited);
            let legs = rig.inverse(&out);
            for i in 0..6 {
                let v = (legs[i] - prev[i]) / 0.02;
                let a = (v - prev_v[i]) / 0.02;
                let c = WorkspaceConfig::default();
                assert!(v.abs() <= c.leg_velocity_max_mps * 1.02, "v {v}");
                assert!(a.abs() <= c.leg_acceleration_max_mps2 * 1.02, "a {a}");
                assert!(legs[i] >= rig.leg_min_m() + c.leg_margin_m - 1e-9);
                assert!(legs[i] <= rig.leg_max_m() - c.leg_margin_m + 1e-9);
                prev_v[i] = v;
            }
            prev = legs;
        }
        assert!(limited > 5, "the step was braked: {limited}");
        assert_eq!(s.fk_failures, 0);
    }
}
