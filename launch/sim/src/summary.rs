//! Running summary of a simulation: peaks and limit violations.

use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::frames::POSE_AXES;
use hexacue_common::wire::SupervisorState;
use hexacue_kinematics::supervisor::Supervisor;
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::MpcStats;

use crate::chain::FrameRecord;

/// Frames in which a commanded leg would have broken each limit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LimitCounts {
    /// Length outside `[leg_min_m, leg_max_m]` of `[kinematics]`, or non-finite.
    pub length: u64,
    /// Velocity above `graph.supervisor.leg_velocity_max_mps`.
    pub velocity: u64,
    /// Acceleration above `graph.supervisor.leg_acceleration_max_mps2`.
    pub acceleration: u64,
    /// Frames with any of the above.
    pub any: u64,
}

/// Servo-emulator figures of a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct ServoSummary {
    /// Largest |following error| over all axes, m.
    pub max_following_error_m: f64,
    /// Largest |actual − commanded| leg length over all axes, m (includes the
    /// interpolation delay of the drives).
    pub max_command_error_m: f64,
    /// Largest |i_q| over all axes, A.
    pub max_iq_a: f64,
    /// Frames in which any axis reported a fault.
    pub fault_frames: u64,
    /// Frames in which any axis was not in *operation enabled*.
    pub not_enabled_frames: u64,
}

/// What the safety supervisor did over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SupervisorSummary {
    /// Frames in which its limit filter changed the washout's command.
    pub interventions: u64,
    /// Commands it rejected (non-finite or out of the leg range).
    pub rejected: u64,
    /// State transitions.
    pub transitions: u64,
    /// Frames spent in each state, by [`SupervisorState`] code − 1
    /// (parked, engaging, running, hold, parking, fault).
    pub frames_in: [u64; 6],
    /// State at the end of the run.
    pub final_state: u32,
    /// Frames of vehicle motion the plausibility guard replaced.
    pub motion_rejected: u64,
}

/// The model-predictive mode's solves over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MpcSummary {
    /// Frames solved.
    pub solves: u64,
    /// Frames that got the classical output.
    pub fallbacks: u64,
    /// Solves accepted at the iteration limit with a small primal residual.
    pub inaccurate: u64,
    /// Solve time percentiles 50, 99, 99.9 (10 µs bins) and maximum, s.
    pub p50_s: f64,
    /// 99th percentile, s.
    pub p99_s: f64,
    /// 99.9th percentile, s.
    pub p999_s: f64,
    /// Longest, s.
    pub max_s: f64,
}

/// Peaks and counts accumulated over the frames of a run.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Frames simulated.
    pub frames: u64,
    /// Most negative commanded value per pose axis (m or rad).
    pub pose_min: [f64; 6],
    /// Most positive commanded value per pose axis (m or rad).
    pub pose_max: [f64; 6],
    /// Peak use of each leg's stroke: |l − l_neutral| over the room on that
    /// side (l_max − l_neutral or l_neutral − l_min), in %; 100 % = at a limit.
    pub leg_use_pct: [f64; 6],
    /// Peak commanded leg speed, m/s.
    pub peak_leg_velocity_mps: f64,
    /// Peak commanded leg acceleration, m/s².
    pub peak_leg_acceleration_mps2: f64,
    /// Frames in which the washout's command would have exceeded a limit
    /// (before the supervisor).
    pub limits: LimitCounts,
    /// Frames in which the leg command sent to the drives exceeded a limit
    /// (after the supervisor: must stay 0).
    pub sent_limits: LimitCounts,
    /// What the supervisor did.
    pub supervisor: SupervisorSummary,
    /// Frames in which the washout's workspace stage scaled the pose toward
    /// neutral, and the smallest scale.
    pub workspace_scaled: u64,
    /// Smallest scale toward neutral (1 = none).
    pub workspace_min_scale: f64,
    /// Frames in which the workspace stage's leg limits acted.
    pub workspace_limited: u64,
    /// Servo figures (when the emulator ran).
    pub servo: Option<ServoSummary>,
    /// The model-predictive mode's solves (in that mode).
    pub mpc: Option<MpcSummary>,
    leg_min: f64,
    leg_max: f64,
    leg_neutral: f64,
    v_max: f64,
    a_max: f64,
    requested: LegTrack,
    sent: LegTrack,
}

/// Finite differences of one leg-length stream, for the limit counts.
#[derive(Debug, Clone, Copy, Default)]
struct LegTrack {
    prev_legs: Option<[f64; 6]>,
    prev_vel: Option<[f64; 6]>,
}

impl Summary {
    /// An empty summary for `platform` with the leg limits of `cfg`.
    pub fn new(platform: &StewartPlatform, cfg: &Config) -> Summary {
        Summary {
            frames: 0,
            pose_min: [0.0; 6],
            pose_max: [0.0; 6],
            leg_use_pct: [0.0; 6],
            peak_leg_velocity_mps: 0.0,
            peak_leg_acceleration_mps2: 0.0,
            limits: LimitCounts::default(),
            sent_limits: LimitCounts::default(),
            supervisor: SupervisorSummary::default(),
            workspace_scaled: 0,
            workspace_min_scale: 1.0,
            workspace_limited: 0,
            servo: None,
            mpc: None,
            leg_min: platform.leg_min_m(),
            leg_max: platform.leg_max_m(),
            leg_neutral: platform.neutral_leg_length_m(),
            v_max: cfg.graph.supervisor.leg_velocity_max_mps,
            a_max: cfg.graph.supervisor.leg_acceleration_max_mps2,
            requested: LegTrack::default(),
            sent: LegTrack::default(),
        }
    }

    /// Account for one frame.
    pub fn add(&mut self, r: &FrameRecord) {
        self.frames += 1;
        let ws = &r.washout.workspace;
        self.workspace_scaled += u64::from(ws.scale < 1.0);
        self.workspace_min_scale = self.workspace_min_scale.min(ws.scale);
        self.workspace_limited += u64::from(ws.limited);
        let pose = r.washout.pose.to_array();
        for (i, &v) in pose.iter().enumerate() {
            self.pose_min[i] = self.pose_min[i].min(v);
            self.pose_max[i] = self.pose_max[i].max(v);
        }
        for (i, &l) in r.legs_m.iter().enumerate() {
            let room = if l >= self.leg_neutral {
                self.leg_max - self.leg_neutral
            } else {
                self.leg_neutral - self.leg_min
            };
            let used = 100.0 * (l - self.leg_neutral).abs() / room;
            if used > self.leg_use_pct[i] {
                self.leg_use_pct[i] = used;
            }
        }
        let pose_finite = pose.iter().all(|v| v.is_finite());
        let (v_peak, a_peak) = self.count(r.legs_m, pose_finite, false);
        self.peak_leg_velocity_mps = self.peak_leg_velocity_mps.max(v_peak);
        self.peak_leg_acceleration_mps2 = self.peak_leg_acceleration_mps2.max(a_peak);
        self.count(r.command.legs_m, true, true);
        let code = r.command.state.code() as usize;
        if let Some(n) = self.supervisor.frames_in.get_mut(code.wrapping_sub(1)) {
            *n += 1;
        }

        if let Some(s) = &r.servo {
            let sum = self.servo.get_or_insert_with(ServoSummary::default);
            let fb = &s.feedback;
            for i in 0..6 {
                sum.max_following_error_m =
                    sum.max_following_error_m.max(fb.following_error_m[i].abs());
                sum.max_command_error_m = sum
                    .max_command_error_m
                    .max((fb.actual_leg_m[i] - r.command.legs_m[i]).abs());
                sum.max_iq_a = sum.max_iq_a.max(fb.iq_a[i].abs());
            }
            sum.fault_frames += u64::from(fb.fault_code.iter().any(|&c| c != 0));
            // 4 = operation enabled (CiA 402 state code).
            sum.not_enabled_frames += u64::from(s.state.iter().any(|&c| c != 4));
        }
    }

    /// Count the limits `legs` breaks this frame (the washout's request, or
    /// with `sent` what went to the drives); returns the peak |velocity|
    /// and |acceleration| of the frame.
    fn count(&mut self, legs: [f64; 6], finite: bool, sent: bool) -> (f64, f64) {
        // A rate clamped to its limit may come out a rounding error above
        // it in a finite difference: that is not a violation.
        const ROUNDING: f64 = 1.0 + 1e-9;
        let (lo, hi) = (self.leg_min, self.leg_max);
        let (v_max, a_max) = (self.v_max * ROUNDING, self.a_max * ROUNDING);
        let track = if sent {
            &mut self.sent
        } else {
            &mut self.requested
        };
        let length = !finite || legs.iter().any(|&l| !(l >= lo && l <= hi));
        let (mut velocity, mut acceleration) = (false, false);
        let (mut v_peak, mut a_peak) = (0.0f64, 0.0f64);
        if let Some(prev) = track.prev_legs {
            let vel: [f64; 6] = std::array::from_fn(|i| (legs[i] - prev[i]) / FRAME_PERIOD_S);
            for v in vel {
                v_peak = v_peak.max(v.abs());
                // NaN counts as a violation.
                velocity |= v.is_nan() || v.abs() > v_max;
            }
            if let Some(pv) = track.prev_vel {
                for i in 0..6 {
                    let a = (vel[i] - pv[i]) / FRAME_PERIOD_S;
                    a_peak = a_peak.max(a.abs());
                    acceleration |= a.is_nan() || a.abs() > a_max;
                }
            }
            track.prev_vel = Some(vel);
        }
        track.prev_legs = Some(legs);
        let c = if sent {
            &mut self.sent_limits
        } else {
            &mut self.limits
        };
        c.length += u64::from(length);
        c.velocity += u64::from(velocity);
        c.acceleration += u64::from(acceleration);
        c.any += u64::from(length || velocity || acceleration);
        (v_peak, a_peak)
    }

    /// Take the supervisor's counters and the guard's rejections at the end
    /// of the run.
    pub fn finish(&mut self, sup: &Supervisor, motion_rejected: u64) {
        let s = &mut self.supervisor;
        s.interventions = sup.interventions();
        s.rejected = sup.rejected();
        s.transitions = sup.transitions();
        s.final_state = sup.state().code();
        s.motion_rejected = motion_rejected;
    }

    /// Take the model-predictive mode's counters at the end of the run.
    pub fn set_mpc(&mut self, stats: Option<&MpcStats>) {
        self.mpc = stats.map(|m| MpcSummary {
            solves: m.solves,
            fallbacks: m.fallbacks,
            inaccurate: m.inaccurate,
            p50_s: m.percentile_s(50.0),
            p99_s: m.percentile_s(99.0),
            p999_s: m.percentile_s(99.9),
            max_s: m.max_solve_s,
        });
    }

    /// Highest leg use over all legs, %.
    pub fn peak_leg_use_pct(&self) -> f64 {
        self.leg_use_pct.iter().copied().fold(0.0, f64::max)
    }

    /// The short human-readable report `hexacue sim` prints.
    pub fn report(&self) -> String {
        let mut s = format!(
            "frames: {} ({:.2} s)\npeak excursion per axis (commanded):\n",
            self.frames,
            self.frames as f64 * FRAME_PERIOD_S
        );
        for (i, name) in POSE_AXES.iter().enumerate() {
            if i < 3 {
                s.push_str(&format!(
                    "  {name:<5} {:+8.1} .. {:+8.1} mm\n",
                    self.pose_min[i] * 1e3,
                    self.pose_max[i] * 1e3
                ));
            } else {
                s.push_str(&format!(
                    "  {name:<5} {:+8.2} .. {:+8.2} deg\n",
                    self.pose_min[i].to_degrees(),
                    self.pose_max[i].to_degrees()
                ));
            }
        }
        let legs: Vec<String> = self.leg_use_pct.iter().map(|p| format!("{p:.1}")).collect();
        s.push_str(&format!(
            "peak leg use: {:.1} % of stroke (per leg: {} %)\n",
            self.peak_leg_use_pct(),
            legs.join(", ")
        ));
        s.push_str(&format!(
            "peak leg velocity: {:.3} m/s (limit {}), acceleration: {:.2} m/s² (limit {})\n",
            self.peak_leg_velocity_mps, self.v_max, self.peak_leg_acceleration_mps2, self.a_max
        ));
        s.push_str(&format!(
            "frames with a limit exceeded by the washout's command: {} (length {}, velocity {}, acceleration {})\n",
            self.limits.any, self.limits.length, self.limits.velocity, self.limits.acceleration
        ));
        let sup = &self.supervisor;
        let state = |code: u32| SupervisorState::from_code(code).map_or("?", |s| s.name());
        let states: Vec<String> = sup
            .frames_in
            .iter()
            .enumerate()
            .filter(|(_, &n)| n > 0)
            .map(|(i, n)| format!("{} {n}", state(i as u32 + 1)))
            .collect();
        s.push_str(&format!(
            "supervisor: {} interventions, {} rejected, {} transitions, ended {}; frames per state: {}\n",
            sup.interventions,
            sup.rejected,
            sup.transitions,
            state(sup.final_state),
            states.join(", ")
        ));
        s.push_str(&format!(
            "frames with a limit exceeded by the leg command sent to the drives: {}\n",
            self.sent_limits.any
        ));
        if sup.motion_rejected > 0 {
            s.push_str(&format!(
                "implausible vehicle-motion frames replaced by the last good one: {}\n",
                sup.motion_rejected
            ));
        }
        s.push_str(&format!(
            "workspace stage: pose scaled toward neutral in {} frames (smallest scale {:.3}), leg limits in {} frames\n",
            self.workspace_scaled, self.workspace_min_scale, self.workspace_limited
        ));
        if let Some(m) = &self.mpc {
            s.push_str(&format!(
                "mpc: {} solves, {} fallbacks to the classical output, {} accepted at the iteration limit; solve time p50 {:.3} ms, p99 {:.3} ms, p99.9 {:.3} ms, max {:.3} ms\n",
                m.solves,
                m.fallbacks,
                m.inaccurate,
                m.p50_s * 1e3,
                m.p99_s * 1e3,
                m.p999_s * 1e3,
                m.max_s * 1e3
            ));
        }
        if let Some(v) = &self.servo {
            s.push_str(&format!(
                "servo: max following error {:.3} mm, max |actual − command| {:.2} mm, max |iq| {:.2} A, fault frames {}, frames not enabled {}\n",
                v.max_following_error_m * 1e3,
                v.max_command_error_m * 1e3,
                v.max_iq_a,
                v.fault_frames,
                v.not_enabled_frames
            ));
        }
        s
    }
}
