//! The safety supervisor between the washout and the servo drives.
//!
//! [`Supervisor::check`] runs once per frame: it turns the newest platform
//! pose command into leg lengths and emits a leg command that is always
//! within the leg-length range (with margin), the leg velocity and the leg
//! acceleration limits — whatever arrives upstream (see [`filter`]). It is a
//! plain state machine, tested without shared memory:
//!
//! ```text
//!   parked ──engage──▶ engaging ──settled──▶ running ◀──┐
//!     ▲                   │  ▲                 │         │ upstream back
//!     │                   ▼  │ upstream back   ▼ miss    │
//!     └──settled── parking ◀─┴── N misses ──── hold ─────┘
//!   any ──feedback lost / axis fault / following error / e-stop──▶ fault ──reset──▶ parked
//! ```
//!
//! - NaN/Inf poses and poses whose legs leave the range are rejected (and
//!   counted); a rejected frame counts as a missed one.
//! - Hold keeps the last accepted target; after `misses_before_park`
//!   consecutive bad frames the platform parks at the park ramp's limits.
//! - Engaging starts from the actual legs (servo feedback) and ramps with
//!   the engage limits; it becomes running once the output has settled on
//!   the live command. Re-engaging after hold or parking continues from the
//!   filter's state, so the command never jumps.
//! - An intervention is counted for every frame in running where the
//!   filter's output differs from the target, and for every frame in any
//!   state where a hard limit cut the filter's own tracking command.
//!
//! ```
//! use hexacue_common::config::Config;
//! use hexacue_common::wire::{ControlCommand, SupervisorState};
//! use hexacue_kinematics::{supervisor::Supervisor, StewartPlatform};
//! let cfg = Config::default();
//! let rig = StewartPlatform::new(&cfg.kinematics).unwrap();
//! let mut sup = Supervisor::new(&cfg.graph, rig).unwrap();
//! assert_eq!(sup.state(), SupervisorState::Parked);
//! assert!(sup.control(ControlCommand::Engage).accepted == 1);
//! ```

pub mod filter;
#[cfg(test)]
mod tests;

use hexacue_common::config::graph::{GraphConfig, SupervisorConfig};
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::{
    ControlCommand, ControlResponse, ServoFeedback, SupervisorFault, SupervisorState,
};
use hexacue_common::Pose;

use crate::StewartPlatform;
use filter::{HardLimits, LegFilter, Tracking};

/// Why a supervisor could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SupervisorError {
    /// The margin leaves no usable leg range.
    #[error("graph.supervisor.leg_margin_m = {margin_m} leaves no leg range between {min_m} m and {max_m} m")]
    NoRange {
        /// Margin, m.
        margin_m: f64,
        /// Leg minimum, m.
        min_m: f64,
        /// Leg maximum, m.
        max_m: f64,
    },
    /// The park pose needs legs outside the range.
    #[error("graph.supervisor.park_pose is not reachable within the leg range and margin")]
    ParkUnreachable,
}

/// What arrived for this frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct SupervisorInput<'a> {
    /// A new pose command (`None`: nothing new this frame).
    pub command: Option<&'a Pose>,
    /// Upstream deadline misses counted since the previous check.
    pub missed: u32,
    /// The newest servo feedback, if any arrived since the previous check.
    pub feedback: Option<&'a ServoFeedback>,
    /// The feedback link has missed `feedback_misses_before_fault`
    /// consecutive deadlines.
    pub feedback_lost: bool,
}

/// The leg command for this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorOutput {
    /// Commanded leg lengths, m.
    pub legs_m: [f64; 6],
    /// Commanded leg velocities, m/s.
    pub velocity_mps: [f64; 6],
    /// Drives should be enabled.
    pub enable: bool,
    /// State after this frame.
    pub state: SupervisorState,
}

/// The safety supervisor.
#[derive(Debug, Clone)]
pub struct Supervisor {
    cfg: SupervisorConfig,
    misses_before_park: u64,
    platform: StewartPlatform,
    hard: HardLimits,
    park_legs: [f64; 6],
    filter: LegFilter,
    state: SupervisorState,
    fault: SupervisorFault,
    engage_requested: bool,
    /// Accepted target and its previous value (for the reference velocity).
    target: Option<[f64; 6]>,
    prev_target: Option<[f64; 6]>,
    bad_frames: u64,
    /// Frames since the engage began waiting for the drives.
    enabling_frames: u64,
    drives_enabled: bool,
    hold_from: SupervisorState,
    interventions: u64,
    rejected: u64,
    transitions: u64,
}

/// CiA 402 statusword: "operation enabled" under mask 0x6F.
const SW_OP_ENABLED_MASK: u16 = 0x006F;
const SW_OP_ENABLED: u16 = 0x0027;
/// CiA 402 statusword fault bit.
const SW_FAULT: u16 = 0x0008;

impl Supervisor {
    /// A parked supervisor for `platform` with the `[graph]` settings.
    pub fn new(graph: &GraphConfig, platform: StewartPlatform) -> Result<Self, SupervisorError> {
        let cfg = graph.supervisor.clone();
        let (min_m, max_m) = (platform.leg_min_m(), platform.leg_max_m());
        let hard = HardLimits {
            lo_m: min_m + cfg.leg_margin_m,
            hi_m: max_m - cfg.leg_margin_m,
            v_mps: cfg.leg_velocity_max_mps,
            a_mps2: cfg.leg_acceleration_max_mps2,
            j_mps3: cfg.leg_jerk_max_mps3,
        };
        if hard.lo_m >= hard.hi_m {
            return Err(SupervisorError::NoRange {
                margin_m: cfg.leg_margin_m,
                min_m,
                max_m,
            });
        }
        let park_legs = platform.inverse(&cfg.park_pose.pose());
        if !legs_in(&park_legs, &hard) {
            return Err(SupervisorError::ParkUnreachable);
        }
        Ok(Supervisor {
            misses_before_park: u64::from(graph.misses_before_park),
            filter: LegFilter::new(park_legs, FRAME_PERIOD_S, &hard),
            cfg,
            platform,
            hard,
            park_legs,
            state: SupervisorState::Parked,
            fault: SupervisorFault::None,
            engage_requested: false,
            target: None,
            prev_target: None,
            bad_frames: 0,
            enabling_frames: 0,
            drives_enabled: false,
            hold_from: SupervisorState::Running,
            interventions: 0,
            rejected: 0,
            transitions: 0,
        })
    }

    /// Current state.
    pub fn state(&self) -> SupervisorState {
        self.state
    }

    /// Latched fault ([`SupervisorFault::None`] unless in fault).
    pub fn fault(&self) -> SupervisorFault {
        self.fault
    }

    /// Frames in running or hold where the filter changed the command.
    pub fn interventions(&self) -> u64 {
        self.interventions
    }

    /// Rejected pose commands.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// State transitions since construction.
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// The hard limits applied to every leg.
    pub fn hard_limits(&self) -> &HardLimits {
        &self.hard
    }

    /// Leg lengths of the park pose, m.
    pub fn park_legs(&self) -> &[f64; 6] {
        &self.park_legs
    }

    /// The operator wants the platform engaged.
    pub fn engage_requested(&self) -> bool {
        self.engage_requested
    }

    /// Handle a control-service command; the answer tells whether it was
    /// accepted and the state after it.
    pub fn control(&mut self, cmd: ControlCommand) -> ControlResponse {
        let accepted = match cmd {
            ControlCommand::Engage => {
                let ok = self.state != SupervisorState::Fault;
                if ok {
                    self.engage_requested = true;
                }
                ok
            }
            ControlCommand::Park => {
                self.engage_requested = false;
                if matches!(
                    self.state,
                    SupervisorState::Engaging | SupervisorState::Running | SupervisorState::Hold
                ) {
                    self.go(SupervisorState::Parking);
                }
                true
            }
            ControlCommand::Estop => {
                self.latch(SupervisorFault::Estop);
                true
            }
            ControlCommand::Reset => {
                if self.state == SupervisorState::Fault {
                    self.fault = SupervisorFault::None;
                    self.engage_requested = false;
                    self.go(SupervisorState::Parked);
                }
                true
            }
            ControlCommand::Status => true,
        };
        self.response(accepted)
    }

    /// The current state as a control-service answer.
    pub fn response(&self, accepted: bool) -> ControlResponse {
        ControlResponse {
            accepted: u32::from(accepted),
            state: self.state.code(),
            fault: self.fault.code(),
            engage_requested: u32::from(self.engage_requested),
            transitions: self.transitions,
            interventions: self.interventions,
            rejected: self.rejected,
        }
    }

    /// One frame: accept or reject the command, run the state machine, step
    /// the limit filter, return the leg command.
    pub fn check(&mut self, input: &SupervisorInput) -> SupervisorOutput {
        let fresh = self.accept(input);
        if let Some(fb) = input.feedback {
            self.watch_feedback(fb);
        }
        if input.feedback_lost && self.drives_expected() {
            self.latch(SupervisorFault::FeedbackLost);
        }
        self.advance(fresh, input.feedback);
        let enable = self.drives_expected();
        self.drives_enabled = enable;
        SupervisorOutput {
            legs_m: *self.filter.position(),
            velocity_mps: *self.filter.velocity(),
            enable,
            state: self.state,
        }
    }

    /// Validate the pose; update the target and the bad-frame count.
    /// Returns true when a valid command arrived this frame.
    fn accept(&mut self, input: &SupervisorInput) -> bool {
        let legs = input.command.and_then(|pose| {
            let legs = self.platform.inverse(pose);
            let ok = pose.is_finite() && legs_in(&legs, &self.hard);
            if !ok {
                self.rejected += 1;
            }
            ok.then_some(legs)
        });
        match legs {
            Some(l) => {
                self.prev_target = self.target.or(Some(l));
                self.target = Some(l);
                self.bad_frames = 0;
                true
            }
            None => {
                let bad = u64::from(input.missed) + u64::from(input.command.is_some());
                self.bad_frames += bad;
                // The reference stops moving while nothing valid arrives.
                self.prev_target = self.target;
                false
            }
        }
    }

    fn watch_feedback(&mut self, fb: &ServoFeedback) {
        let axis_fault = (0..6).any(|i| fb.fault_code[i] != 0 || fb.statusword[i] & SW_FAULT != 0);
        if axis_fault && self.state != SupervisorState::Fault {
            self.latch(SupervisorFault::AxisFault);
            return;
        }
        let all_enabled = (0..6).all(|i| fb.statusword[i] & SW_OP_ENABLED_MASK == SW_OP_ENABLED);
        let following = (0..6).any(|i| {
            let e = fb.following_error_m[i];
            !e.is_finite() || e.abs() > self.cfg.following_error_max_m
        });
        if following && all_enabled && self.drives_enabled && self.ramping_or_running() {
            self.latch(SupervisorFault::FollowingError);
        }
    }

    fn advance(&mut self, fresh: bool, fb: Option<&ServoFeedback>) {
        use SupervisorState as S;
        let v_ref = self.reference_velocity();
        match self.state {
            S::Parked | S::Fault => {
                // Commanded = where the platform is, so enabling is bumpless.
                if let Some(fb) = fb {
                    self.filter.reset(fb.actual_leg_m, &self.hard);
                }
                let can_engage =
                    self.state == S::Parked && self.engage_requested && fresh && fb.is_some();
                if can_engage {
                    self.enabling_frames = 0;
                    self.go(S::Engaging);
                }
            }
            S::Engaging => {
                if !fresh && self.bad_frames > 0 {
                    self.hold_from = S::Engaging;
                    self.go(S::Hold);
                    self.track_hold();
                    return;
                }
                if !self.drives_ready(fb) {
                    self.enabling_frames += 1;
                    if self.enabling_frames as f64 * FRAME_PERIOD_S > self.cfg.enable_timeout_s {
                        self.latch(SupervisorFault::EnableTimeout);
                    }
                    // Hold the actual position while the drives power up.
                    if let Some(fb) = fb {
                        self.filter.reset(fb.actual_leg_m, &self.hard);
                    }
                    return;
                }
                let target = self.target.unwrap_or(self.park_legs);
                let track = self.engage_tracking();
                self.step_counted(&target, &v_ref, &track, false);
                if self.filter.settled(
                    &target,
                    &v_ref,
                    self.cfg.settle_tolerance_m,
                    self.cfg.settle_velocity_mps,
                ) {
                    self.go(S::Running);
                }
            }
            S::Running => {
                if !fresh && self.bad_frames > 0 {
                    self.hold_from = S::Running;
                    self.go(S::Hold);
                    self.track_hold();
                    return;
                }
                let target = self.target.unwrap_or(self.park_legs);
                let track = self.full_tracking();
                self.step_counted(&target, &v_ref, &track, true);
            }
            S::Hold => {
                if fresh {
                    let back = self.hold_from;
                    self.go(back);
                    let target = self.target.unwrap_or(self.park_legs);
                    let track = if back == S::Engaging {
                        self.engage_tracking()
                    } else {
                        self.full_tracking()
                    };
                    self.step_counted(&target, &v_ref, &track, back == S::Running);
                    return;
                }
                if self.bad_frames >= self.misses_before_park {
                    self.go(S::Parking);
                    self.track_park();
                    return;
                }
                self.track_hold();
            }
            S::Parking => {
                if fresh && self.engage_requested {
                    self.go(S::Engaging);
                    self.enabling_frames = 0;
                    let target = self.target.unwrap_or(self.park_legs);
                    let track = self.engage_tracking();
                    self.step_counted(&target, &v_ref, &track, false);
                    return;
                }
                self.track_park();
                if self.filter.settled(
                    &self.park_legs,
                    &[0.0; 6],
                    self.cfg.settle_tolerance_m,
                    self.cfg.settle_velocity_mps,
                ) {
                    self.go(S::Parked);
                }
            }
        }
    }

    /// Step the filter; a hard-limit cut is always an intervention, a
    /// deviation from the target only where the target should pass unchanged
    /// (`follow`: running).
    fn step_counted(
        &mut self,
        target: &[f64; 6],
        v_ref: &[f64; 6],
        track: &Tracking,
        follow: bool,
    ) {
        let rep = self.filter.step(target, v_ref, track, &self.hard);
        if rep.hard_limited || (follow && rep.deviated) {
            self.interventions += 1;
        }
    }

    fn engage_tracking(&self) -> Tracking {
        Tracking {
            v_rel_mps: self.cfg.engage_velocity_mps,
            a_mps2: self.cfg.engage_acceleration_mps2,
        }
    }

    fn track_hold(&mut self) {
        let target = self.target.unwrap_or(*self.filter.position());
        let track = self.full_tracking();
        self.step_counted(&target, &[0.0; 6], &track, false);
    }

    fn track_park(&mut self) {
        let track = Tracking {
            v_rel_mps: self.cfg.park_velocity_mps,
            a_mps2: self.cfg.park_acceleration_mps2,
        };
        let park = self.park_legs;
        self.step_counted(&park, &[0.0; 6], &track, false);
    }

    fn full_tracking(&self) -> Tracking {
        Tracking {
            v_rel_mps: self.hard.v_mps,
            a_mps2: self.hard.a_mps2,
        }
    }

    /// Target velocity from the last two accepted targets; a jump larger
    /// than the velocity limit allows is a step, not motion.
    fn reference_velocity(&self) -> [f64; 6] {
        match (self.target, self.prev_target) {
            (Some(t), Some(p)) => core::array::from_fn(|i| {
                let v = (t[i] - p[i]) / FRAME_PERIOD_S;
                if v.abs() <= self.hard.v_mps {
                    v
                } else {
                    0.0
                }
            }),
            _ => [0.0; 6],
        }
    }

    fn drives_ready(&self, fb: Option<&ServoFeedback>) -> bool {
        self.drives_enabled
            && fb.is_some_and(|fb| {
                (0..6).all(|i| fb.statusword[i] & SW_OP_ENABLED_MASK == SW_OP_ENABLED)
            })
    }

    fn drives_expected(&self) -> bool {
        self.ramping_or_running()
    }

    fn ramping_or_running(&self) -> bool {
        matches!(
            self.state,
            SupervisorState::Engaging
                | SupervisorState::Running
                | SupervisorState::Hold
                | SupervisorState::Parking
        )
    }

    fn latch(&mut self, code: SupervisorFault) {
        self.fault = code;
        self.engage_requested = false;
        self.go(SupervisorState::Fault);
    }

    fn go(&mut self, to: SupervisorState) {
        if self.state != to {
            self.state = to;
            self.transitions += 1;
        }
    }
}

fn legs_in(legs: &[f64; 6], hard: &HardLimits) -> bool {
    legs.iter()
        .all(|l| l.is_finite() && *l >= hard.lo_m && *l <= hard.hi_m)
}
