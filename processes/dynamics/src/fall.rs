//! Capsize detection, the fall and the restart, decided once per frame.
//!
//! - **Riding → fallen** (a capsize): the lean has been held at
//!   `lean.max_deg` (its target beyond the limit: the turn asks for more
//!   lean than the bicycle can take) for `fall.capsize_time_s` without
//!   coming off it, or the bicycle slides sideways: its velocity over the
//!   ground points more than `fall.sideslip_max_deg` off the heading, above
//!   [`SIDESLIP_MIN_MPS`]. A slide of the tyres alone is no fall: it ends
//!   when the rider steers back or slows, and so does a lean that comes off
//!   its limit in time.
//! - **Fallen → down**: the bicycle falls onto its side (the lean goes to
//!   its limit) while bicycle and rider slide to a stop at
//!   `fall.slide_friction_coeff`·g (the model's fallen branch); below
//!   [`REST_MPS`] and [`REST_RAD_S`] the motion is set to rest.
//! - **Down → riding**: after `fall.restart_after_s` at rest the rider
//!   stands the bicycle up — at once, lean and lean rate to 0, so there is
//!   no motion cue of it — and rides on from where it lies (0 = stay down
//!   until [`crate::Bicycle::restart`]).

use hexacue_common::config::rider::FallConfig;

use crate::model::{ix, Params, Phase, Vector};

/// Speed below which a sliding fallen bicycle is at rest, m/s.
pub const REST_MPS: f64 = 0.05;
/// Yaw rate below which a sliding fallen bicycle is at rest, rad/s.
pub const REST_RAD_S: f64 = 0.05;
/// Speed over the ground above which the sideslip can capsize, m/s (below
/// it a sideslip angle means little: at walking pace the kinematic turn
/// itself has up to 18°).
pub const SIDESLIP_MIN_MPS: f64 = 1.0;

/// The fall state machine's timers and counter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Falls {
    capsize_time_s: f64,
    /// tan of the largest sideslip.
    tan_sideslip_max: f64,
    restart_after_s: f64,
    /// Time the lean has been held at its limit, s.
    pub at_limit_s: f64,
    /// Time at rest after the fall, s.
    pub down_s: f64,
    /// Falls since construction.
    pub count: u64,
}

impl Falls {
    /// From a validated config.
    pub fn new(cfg: &FallConfig) -> Self {
        Falls {
            capsize_time_s: cfg.capsize_time_s,
            tan_sideslip_max: cfg.sideslip_max_deg.to_radians().tan(),
            restart_after_s: cfg.restart_after_s,
            at_limit_s: 0.0,
            down_s: 0.0,
            count: 0,
        }
    }

    /// Clear the timers (the counter stays).
    pub fn clear(&mut self) {
        self.at_limit_s = 0.0;
        self.down_s = 0.0;
    }

    /// After a frame of `dt_s` that ended in `x`: the phase of the next
    /// frame. Sets the motion to rest when a slide stops and the lean
    /// upright when the rider rides on.
    pub fn after_frame(&mut self, phase: Phase, p: &Params, x: &mut Vector, dt_s: f64) -> Phase {
        match phase {
            Phase::Riding => {
                if x[ix::PHI].abs() >= p.lean_max() {
                    self.at_limit_s += dt_s;
                } else {
                    self.at_limit_s = 0.0;
                }
                let (u, v) = (x[ix::U], x[ix::V]);
                let sideways = u.hypot(v) > SIDESLIP_MIN_MPS && v.abs() > self.tan_sideslip_max * u;
                // The small bias keeps k frames of dt from missing k·dt.
                if sideways || self.at_limit_s >= self.capsize_time_s - 1e-9 {
                    self.count += 1;
                    self.clear();
                    Phase::Fallen
                } else {
                    Phase::Riding
                }
            }
            Phase::Fallen => {
                let speed = x[ix::U].hypot(x[ix::V]);
                if speed < REST_MPS && x[ix::R].abs() < REST_RAD_S {
                    x[ix::U] = 0.0;
                    x[ix::V] = 0.0;
                    x[ix::R] = 0.0;
                    self.down_s = 0.0;
                    Phase::Down
                } else {
                    Phase::Fallen
                }
            }
            Phase::Down => {
                self.down_s += dt_s;
                if self.restart_after_s > 0.0 && self.down_s >= self.restart_after_s - 1e-9 {
                    x[ix::PHI] = 0.0;
                    x[ix::PHI_DOT] = 0.0;
                    self.clear();
                    Phase::Riding
                } else {
                    Phase::Down
                }
            }
        }
    }
}
