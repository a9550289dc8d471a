//! Game telemetry to one [`VehicleMotion`] per 20 ms frame, safe against
//! game nonsense (see `docs/outsim.md`, "Game nonsense").
//!
//! Samples ([`MotionSample`], already in ISO 8855) are offered as they
//! arrive; [`TelemetryGuard::frame`] is called once per frame. Per sample:
//!
//! 1. absurd values (acceleration, rate, speed, angle beyond `[input.outsim]`
//!    limits) are rejected and counted;
//! 2. all-zero motion, the same motion as the previous packet (frozen,
//!    repeating), the same time with new content, time backwards, a long
//!    time gap, a teleport (position away from `p + v·Δt`) and a velocity
//!    jump are counted as [`Anomaly`]s and never reach the output; the last
//!    four are discontinuities after which `resume_packets` consecutive
//!    consistent packets are needed before the telemetry is used again;
//! 3. a fresh sample joins the frame's mean (a 20 ms box filter that
//!    resamples the game's 60–100 Hz to 50 Hz). Position and attitude (for
//!    the visual system) follow every well-formed, non-zero sample, nonsense
//!    or not: a car reset to the pits is shown in the pits.
//!
//! Per frame: with fresh samples the output follows them (blending in over
//! `blend_s` after a loss); without, it holds the last value until
//! `timeout_s` has passed since the last fresh sample, then ramps smoothly
//! (smoothstep, C¹) to rest — f = (0, 0, g), ω = 0 — over `decay_s`. A final
//! slew limit (`force_rate_max_mps3`, `angular_accel_max_rad_s2`) bounds
//! every step of the output whatever happens.

use hexacue_common::config::input::OutSimConfig;
use hexacue_common::wire::VehicleMotion;

use super::{rest_motion, Anomaly, RejectReason, SourceCounters, SourceFlags};

/// Largest |angle| accepted, rad (games wrap heading to ±π; some to 0…2π).
const ANGLE_MAX_RAD: f64 = 4.0 * std::f64::consts::PI;
/// Largest |position| accepted, m (the i32 fixed point reaches ±32768 m).
const POSITION_MAX_M: f64 = 40_000.0;
/// Longest frame step the slew limit integrates over, s (a stalled caller
/// must not unlock a large step).
const MAX_FRAME_STEP_S: f64 = 0.1;

/// One telemetry sample in hexacue's frames (see
/// [`super::OutSimPacket::to_sample`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionSample {
    /// Game time, ms (wraps).
    pub time_ms: u32,
    /// Specific force in the vehicle body frame, m/s².
    pub specific_force_mps2: [f64; 3],
    /// Angular velocity in the vehicle body frame, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
    /// Acceleration (no gravity) in the world frame, m/s² (for the limits).
    pub accel_world_mps2: [f64; 3],
    /// Velocity in the world frame, m/s.
    pub velocity_world_mps: [f64; 3],
    /// Position in the world frame, m.
    pub position_m: [f64; 3],
    /// `[roll, pitch, yaw]`, rad (ISO 8855).
    pub attitude_rad: [f64; 3],
    /// Forward speed, m/s.
    pub speed_mps: f64,
}

impl MotionSample {
    fn is_all_zero(&self) -> bool {
        self.accel_world_mps2 == [0.0; 3]
            && self.velocity_world_mps == [0.0; 3]
            && self.position_m == [0.0; 3]
            && self.attitude_rad == [0.0; 3]
            && self.angular_velocity_rad_s == [0.0; 3]
    }

    fn same_motion(&self, o: &MotionSample) -> bool {
        self.accel_world_mps2 == o.accel_world_mps2
            && self.velocity_world_mps == o.velocity_world_mps
            && self.position_m == o.position_m
            && self.attitude_rad == o.attitude_rad
            && self.angular_velocity_rad_s == o.angular_velocity_rad_s
    }

    fn is_finite(&self) -> bool {
        [
            self.specific_force_mps2,
            self.angular_velocity_rad_s,
            self.accel_world_mps2,
            self.velocity_world_mps,
            self.position_m,
            self.attitude_rad,
        ]
        .iter()
        .flatten()
        .all(|v| v.is_finite())
            && self.speed_mps.is_finite()
    }
}

/// The guard's parameters, from `[input.outsim]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardConfig {
    /// See [`OutSimConfig::timeout_s`].
    pub timeout_s: f64,
    /// See [`OutSimConfig::decay_s`].
    pub decay_s: f64,
    /// See [`OutSimConfig::blend_s`].
    pub blend_s: f64,
    /// See [`OutSimConfig::resume_packets`].
    pub resume_packets: u32,
    /// See [`OutSimConfig::max_gap_s`].
    pub max_gap_s: f64,
    /// See [`OutSimConfig::accel_max_mps2`].
    pub accel_max_mps2: f64,
    /// See [`OutSimConfig::angular_velocity_max_rad_s`].
    pub angular_velocity_max_rad_s: f64,
    /// See [`OutSimConfig::speed_max_mps`].
    pub speed_max_mps: f64,
    /// See [`OutSimConfig::teleport_m`].
    pub teleport_m: f64,
    /// See [`OutSimConfig::velocity_jump_mps2`].
    pub velocity_jump_mps2: f64,
    /// See [`OutSimConfig::force_rate_max_mps3`].
    pub force_rate_max_mps3: f64,
    /// See [`OutSimConfig::angular_accel_max_rad_s2`].
    pub angular_accel_max_rad_s2: f64,
}

impl GuardConfig {
    /// From `[input.outsim]` (validated).
    pub fn new(c: &OutSimConfig) -> Self {
        GuardConfig {
            timeout_s: c.timeout_s,
            decay_s: c.decay_s,
            blend_s: c.blend_s,
            resume_packets: c.resume_packets.max(1),
            max_gap_s: c.max_gap_s,
            accel_max_mps2: c.accel_max_mps2,
            angular_velocity_max_rad_s: c.angular_velocity_max_rad_s,
            speed_max_mps: c.speed_max_mps,
            teleport_m: c.teleport_m,
            velocity_jump_mps2: c.velocity_jump_mps2,
            force_rate_max_mps3: c.force_rate_max_mps3,
            angular_accel_max_rad_s2: c.angular_accel_max_rad_s2,
        }
    }
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self::new(&OutSimConfig::default())
    }
}

/// What the output is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Nothing usable yet: at rest.
    NoSignal,
    /// Following the telemetry.
    Live,
    /// Ramping from `from` to the live telemetry since `since_ns`.
    Blending { from: Channels, since_ns: u64 },
    /// Ramping from `from` to rest since `since_ns`.
    Resting { from: Channels, since_ns: u64 },
}

/// The blended channels: specific force, angular velocity, speed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Channels {
    f: [f64; 3],
    w: [f64; 3],
    speed: f64,
}

impl Channels {
    fn rest() -> Self {
        let r = rest_motion();
        Channels {
            f: r.specific_force_mps2,
            w: [0.0; 3],
            speed: 0.0,
        }
    }

    fn lerp(&self, to: &Channels, w: f64) -> Channels {
        let l = |a: f64, b: f64| a + (b - a) * w;
        Channels {
            f: [
                l(self.f[0], to.f[0]),
                l(self.f[1], to.f[1]),
                l(self.f[2], to.f[2]),
            ],
            w: [
                l(self.w[0], to.w[0]),
                l(self.w[1], to.w[1]),
                l(self.w[2], to.w[2]),
            ],
            speed: l(self.speed, to.speed),
        }
    }
}

/// `3u² − 2u³` on `[0, 1]`: starts and ends with zero slope.
fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Step each component of `out` towards `target` by at most `max`; true
/// when a step was limited.
fn slew(out: &mut [f64; 3], target: &[f64; 3], max: f64) -> bool {
    let mut limited = false;
    for k in 0..3 {
        let d = target[k] - out[k];
        let c = d.clamp(-max, max);
        limited |= c != d;
        out[k] += c;
    }
    limited
}

/// Telemetry samples in, one safe [`VehicleMotion`] per frame out.
#[derive(Debug, Clone)]
pub struct TelemetryGuard {
    cfg: GuardConfig,
    /// Last sample of the current consistent chain.
    prev: Option<MotionSample>,
    /// Consistent samples in the current chain.
    chain: u32,
    /// Discontinuity seen, chain not long enough yet.
    resync: bool,
    /// A chain after a discontinuity just became usable: blend it in.
    rejoin: bool,
    sum_f: [f64; 3],
    sum_w: [f64; 3],
    sum_speed: f64,
    fresh: u32,
    last_fresh_ns: u64,
    live: Channels,
    mode: Mode,
    out: Channels,
    pose: VehicleMotion,
    last_frame_ns: Option<u64>,
}

impl TelemetryGuard {
    /// A guard at rest, waiting for telemetry.
    pub fn new(cfg: GuardConfig) -> Self {
        TelemetryGuard {
            cfg,
            prev: None,
            chain: 0,
            resync: true,
            rejoin: false,
            sum_f: [0.0; 3],
            sum_w: [0.0; 3],
            sum_speed: 0.0,
            fresh: 0,
            last_fresh_ns: 0,
            live: Channels::rest(),
            mode: Mode::NoSignal,
            out: Channels::rest(),
            pose: rest_motion(),
            last_frame_ns: None,
        }
    }

    /// The parameters.
    pub fn config(&self) -> &GuardConfig {
        &self.cfg
    }

    /// Offer one sample received at `now_ns`. Returns `true` when it was
    /// fresh (joins this frame's output).
    pub fn offer(&mut self, s: &MotionSample, now_ns: u64, counters: &mut SourceCounters) -> bool {
        let c = &self.cfg;
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if !s.is_finite() {
            counters.reject(RejectReason::NonFinite);
            return false;
        }
        if norm(&s.accel_world_mps2) > c.accel_max_mps2
            || norm(&s.angular_velocity_rad_s) > c.angular_velocity_max_rad_s
            || norm(&s.velocity_world_mps) > c.speed_max_mps
            || s.attitude_rad.iter().any(|a| a.abs() > ANGLE_MAX_RAD)
            || s.position_m.iter().any(|p| p.abs() > POSITION_MAX_M)
        {
            counters.reject(RejectReason::OutOfRange);
            return false;
        }
        counters.accepted += 1;
        if s.is_all_zero() {
            counters.note(Anomaly::AllZero);
            self.prev = None;
            self.resync = true;
            return false;
        }
        // The pose (for the visual system) follows the game even through
        // nonsense: a car reset to the pits is shown in the pits.
        self.pose.position_m = s.position_m;
        self.pose.attitude_rad = s.attitude_rad;
        let Some(p) = self.prev else {
            self.start_chain(s);
            return self.chain_ready(s, now_ns);
        };
        if s.same_motion(&p) {
            counters.note(Anomaly::Frozen);
            return false;
        }
        let dt_ms = s.time_ms.wrapping_sub(p.time_ms) as i32;
        if dt_ms == 0 {
            counters.note(Anomaly::TimeStopped);
            return false;
        }
        if dt_ms < 0 {
            counters.note(Anomaly::TimeBackwards);
            self.start_chain(s);
            return false;
        }
        let dt = f64::from(dt_ms) * 1e-3;
        if dt > c.max_gap_s {
            counters.note(Anomaly::TimeJump);
            self.start_chain(s);
            return false;
        }
        let mut dp = [0.0; 3];
        let mut dv = [0.0; 3];
        for k in 0..3 {
            dp[k] = s.position_m[k] - (p.position_m[k] + p.velocity_world_mps[k] * dt);
            dv[k] = s.velocity_world_mps[k] - p.velocity_world_mps[k];
        }
        if norm(&dp) > c.teleport_m {
            counters.note(Anomaly::Teleport);
            self.start_chain(s);
            return false;
        }
        if norm(&dv) > c.velocity_jump_mps2 * dt {
            counters.note(Anomaly::VelocityJump);
            self.start_chain(s);
            return false;
        }
        self.prev = Some(*s);
        self.chain = self.chain.saturating_add(1);
        self.chain_ready(s, now_ns)
    }

    /// `s` starts a new chain of consistent samples (after a discontinuity).
    fn start_chain(&mut self, s: &MotionSample) {
        self.prev = Some(*s);
        self.chain = 1;
        self.resync = true;
    }

    /// Use `s` if the chain is long enough.
    fn chain_ready(&mut self, s: &MotionSample, now_ns: u64) -> bool {
        if self.resync && self.chain < self.cfg.resume_packets {
            return false;
        }
        if self.resync {
            self.resync = false;
            self.rejoin = true;
        }
        for k in 0..3 {
            self.sum_f[k] += s.specific_force_mps2[k];
            self.sum_w[k] += s.angular_velocity_rad_s[k];
        }
        self.sum_speed += s.speed_mps;
        self.fresh += 1;
        self.last_fresh_ns = now_ns;
        true
    }

    /// The motion for the frame at `now_ns`, and its flags.
    pub fn frame(&mut self, now_ns: u64, counters: &mut SourceCounters) -> (VehicleMotion, u32) {
        let mut flags = 0;
        if self.fresh > 0 {
            let n = f64::from(self.fresh);
            self.live = Channels {
                f: self.sum_f.map(|v| v / n),
                w: self.sum_w.map(|v| v / n),
                speed: self.sum_speed / n,
            };
            self.sum_f = [0.0; 3];
            self.sum_w = [0.0; 3];
            self.sum_speed = 0.0;
            self.fresh = 0;
            if self.rejoin || matches!(self.mode, Mode::NoSignal | Mode::Resting { .. }) {
                self.rejoin = false;
                self.mode = Mode::Blending {
                    from: self.out,
                    since_ns: now_ns,
                };
            }
        } else if matches!(self.mode, Mode::Live | Mode::Blending { .. }) {
            let silent_s = now_ns.saturating_sub(self.last_fresh_ns) as f64 * 1e-9;
            if silent_s > self.cfg.timeout_s {
                counters.note(Anomaly::Timeout);
                counters.lost += 1;
                self.mode = Mode::Resting {
                    from: self.out,
                    since_ns: now_ns,
                };
            } else {
                flags |= SourceFlags::HOLDING;
            }
        }
        let elapsed = |since: u64| now_ns.saturating_sub(since) as f64 * 1e-9;
        let target = match self.mode {
            Mode::NoSignal => {
                flags |= SourceFlags::NO_SIGNAL;
                Channels::rest()
            }
            Mode::Live => self.live,
            Mode::Blending { from, since_ns } => {
                let u = elapsed(since_ns) / self.cfg.blend_s;
                if u >= 1.0 {
                    self.mode = Mode::Live;
                } else {
                    flags |= SourceFlags::BLENDING;
                }
                from.lerp(&self.live, smoothstep(u))
            }
            Mode::Resting { from, since_ns } => {
                flags |= SourceFlags::STALE;
                from.lerp(
                    &Channels::rest(),
                    smoothstep(elapsed(since_ns) / self.cfg.decay_s),
                )
            }
        };
        if self.resync && self.prev.is_some() {
            flags |= SourceFlags::RESYNC;
        }
        match self.last_frame_ns {
            Some(last) => {
                let dt = (now_ns.saturating_sub(last) as f64 * 1e-9).min(MAX_FRAME_STEP_S);
                let mut limited = slew(
                    &mut self.out.f,
                    &target.f,
                    self.cfg.force_rate_max_mps3 * dt,
                );
                limited |= slew(
                    &mut self.out.w,
                    &target.w,
                    self.cfg.angular_accel_max_rad_s2 * dt,
                );
                self.out.speed = target.speed;
                if limited {
                    flags |= SourceFlags::RATE_LIMITED;
                }
            }
            None => self.out = target,
        }
        self.last_frame_ns = Some(now_ns);
        let m = VehicleMotion {
            specific_force_mps2: self.out.f,
            angular_velocity_rad_s: self.out.w,
            speed_mps: self.out.speed,
            ..self.pose
        };
        (m, flags)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: u32, fx: f64) -> MotionSample {
        MotionSample {
            time_ms: t,
            specific_force_mps2: [fx, 0.0, 9.8],
            accel_world_mps2: [fx, 0.0, 0.0],
            velocity_world_mps: [10.0, 0.0, 0.0],
            position_m: [10.0 * f64::from(t) * 1e-3, 0.0, 0.0],
            speed_mps: 10.0,
            ..MotionSample::default()
        }
    }

    #[test]
    fn starts_at_rest_without_signal() {
        let mut g = TelemetryGuard::new(GuardConfig::default());
        let mut c = SourceCounters::default();
        let (m, f) = g.frame(0, &mut c);
        assert_eq!(m, rest_motion());
        assert_eq!(f, SourceFlags::NO_SIGNAL);
    }

    #[test]
    fn a_chain_needs_resume_packets_then_blends() {
        let cfg = GuardConfig::default();
        let mut g = TelemetryGuard::new(cfg);
        let mut c = SourceCounters::default();
        let n = cfg.resume_packets;
        for k in 1..n {
            assert!(
                !g.offer(&sample(10 * k, 1.0), 0, &mut c),
                "packet {k} too early"
            );
        }
        assert!(g.offer(&sample(10 * n, 1.0), 0, &mut c));
        let (_, f) = g.frame(20_000_000, &mut c);
        assert!(f & SourceFlags::BLENDING != 0 && f & SourceFlags::RESYNC == 0);
    }

    #[test]
    fn smoothstep_is_flat_at_both_ends() {
        assert_eq!((smoothstep(-1.0), smoothstep(0.0)), (0.0, 0.0));
        assert_eq!((smoothstep(1.0), smoothstep(2.0)), (1.0, 1.0));
        let e = 1e-4;
        assert!(smoothstep(e) / e < 1e-3 && (1.0 - smoothstep(1.0 - e)) / e < 1e-3);
        assert!((smoothstep(0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn slew_limits_each_component() {
        let mut out = [0.0, 0.0, 0.0];
        assert!(slew(&mut out, &[1.0, -0.05, 0.0], 0.1));
        assert_eq!(out, [0.1, -0.05, 0.0]);
        assert!(!slew(&mut out, &[0.15, -0.05, 0.0], 0.1));
    }
}
