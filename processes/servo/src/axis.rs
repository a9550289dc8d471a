//! One servo axis: drive (CiA 402 device control, demand generation,
//! position/speed/current cascade, fault monitoring), PMSM, inverter with DC
//! bus, and the ball-screw drive train. The leg's motion is integrated by the
//! caller: [`crate::ServoDrives`] couples six axes through the platform, and
//! [`ServoAxis::step_isolated`] runs one axis against a simple load.

use hexacue_common::config::servo::ServoConfig;

use crate::cia402::{self, Command, DriveState};
use crate::control::{position_loop, CurrentLoop, SpeedLoop};
use crate::dc_bus::DcBus;
use crate::demand::Demand;
use crate::drivetrain::{screw_force_n, stop_force_n, Brake};
use crate::fault::{DriveFault, FaultReaction};
use crate::motor::Pmsm;
use crate::params::{DriveParams, LegLimits};

/// CiA 402 modes of operation supported by the emulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OperationMode {
    /// Cyclic synchronous position (8): the normal mode, setpoints are leg
    /// lengths.
    Csp,
    /// Cyclic synchronous velocity (9): the speed loop follows
    /// [`ServoAxis::set_target_velocity_mps`].
    Csv,
    /// Cyclic synchronous torque (10): the current loop follows
    /// [`ServoAxis::set_target_current_a`].
    Cst,
}

/// Statusword bits beyond the state bits.
mod sw {
    pub const VOLTAGE_ENABLED: u16 = 1 << 4;
    pub const WARNING: u16 = 1 << 7;
    pub const REMOTE: u16 = 1 << 9;
    pub const INTERNAL_LIMIT: u16 = 1 << 11;
    pub const FOLLOWING_COMMAND: u16 = 1 << 12;
    pub const FOLLOWING_ERROR: u16 = 1 << 13;
}

/// The monitoring thresholds, copied out of [`crate::params::HotConstants`]
/// for [`ServoAxis::monitor`] (which mutates the axis while it reads them).
#[derive(Clone, Copy)]
struct Thresholds {
    overvoltage_v: f64,
    undervoltage_v: f64,
    overcurrent_sq: f64,
    i2t_budget: f64,
    fe_limit_m: f64,
    quick_stop_decel: f64,
    standstill_mps: f64,
}

impl Thresholds {
    #[inline]
    fn of(h: &crate::params::HotConstants) -> Self {
        Thresholds {
            overvoltage_v: h.overvoltage_v,
            undervoltage_v: h.undervoltage_v,
            overcurrent_sq: h.overcurrent_sq,
            i2t_budget: h.i2t_budget,
            fe_limit_m: h.fe_limit_m,
            quick_stop_decel: h.quick_stop_decel,
            standstill_mps: h.standstill_mps,
        }
    }
}

/// One servo axis (drive + motor + ball screw). See the crate overview.
#[derive(Debug, Clone)]
pub struct ServoAxis {
    p: DriveParams,
    frame_s: f64,
    // Leg motion (integrated by the caller).
    x_m: f64,
    v_mps: f64,
    // Drive.
    state: DriveState,
    mode: OperationMode,
    last_cw: u16,
    fault: Option<DriveFault>,
    reaction: FaultReaction,
    demand: Demand,
    target_vel_mps: f64,
    target_iq_a: f64,
    limit_clamped: bool,
    fe_m: f64,
    since_setpoint_s: f64,
    timeout_s: f64,
    ramp_s: f64,
    // Loops.
    substep: u64,
    speed_count: u32,
    position_count: u32,
    cur: CurrentLoop,
    spd: SpeedLoop,
    w_ref: f64,
    iq_ref: f64,
    theta_q_last: f64,
    w_meas: f64,
    v_next: (f64, f64),
    v_applied: (f64, f64),
    // Power and mechanics.
    motor: Pmsm,
    torque_nm: f64,
    bus: DcBus,
    /// `Σ (v_d·i_d + v_q·i_q)` over the substeps of this speed-loop period
    /// (the inverter power is 1.5 times its mean), W.
    power_sum_w: f64,
    /// `Σ |i|²` over the substeps of this speed-loop period, A².
    i2_sum_a2: f64,
    /// Largest |i_dq|² since [`ServoAxis::take_peak_current_a`], A².
    peak_i2_a2: f64,
    brake: Brake,
    i2t_a2s: f64,
}

impl ServoAxis {
    /// An axis at leg length `x_m`, in *switch on disabled* with the brake
    /// closed. `limits` are the software leg limits (the stroke's switches
    /// and hard stops lie beyond them by `servo.screw.*_overtravel_m`);
    /// `nominal_load_kg` is the load mass per leg the speed gains are
    /// designed for; `frame_s` the setpoint period.
    pub fn new(
        cfg: &ServoConfig,
        limits: LegLimits,
        nominal_load_kg: f64,
        frame_s: f64,
        x_m: f64,
    ) -> Self {
        let p = DriveParams::new(cfg, limits, nominal_load_kg);
        let bus = DcBus::new(&cfg.inverter);
        let mut a = ServoAxis {
            frame_s,
            x_m,
            v_mps: 0.0,
            state: DriveState::NotReadyToSwitchOn,
            mode: OperationMode::Csp,
            last_cw: 0,
            fault: None,
            reaction: FaultReaction::PowerOff,
            // The demand runs at the position-loop rate.
            demand: Demand::new(
                x_m,
                (cfg.control.reference_smoothing_s * cfg.control.position_loop_hz).round() as usize,
                cfg.faults.quick_stop_decel_mps2,
            )
            .extrapolating(
                cfg.control.setpoint_extrapolation_s,
                if cfg.faults.software_limits_enabled {
                    (limits.min_m, limits.max_m)
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                },
            )
            .accelerating_at_most(cfg.control.demand_acceleration_max_mps2),
            target_vel_mps: 0.0,
            target_iq_a: 0.0,
            limit_clamped: false,
            fe_m: 0.0,
            since_setpoint_s: 0.0,
            // Trips during the n-th frame without a setpoint (half a frame
            // of slack for wall-clock jitter).
            timeout_s: (f64::from(cfg.faults.command_timeout_frames) + 0.5) * frame_s,
            ramp_s: 0.0,
            substep: 0,
            speed_count: 0,
            position_count: 0,
            cur: CurrentLoop::default(),
            spd: SpeedLoop::default(),
            w_ref: 0.0,
            iq_ref: 0.0,
            theta_q_last: 0.0,
            w_meas: 0.0,
            v_next: (0.0, 0.0),
            v_applied: (0.0, 0.0),
            motor: Pmsm::default(),
            torque_nm: 0.0,
            bus,
            power_sum_w: 0.0,
            i2_sum_a2: 0.0,
            peak_i2_a2: 0.0,
            brake: Brake::default(),
            i2t_a2s: 0.0,
            p,
        };
        a.place(x_m);
        a
    }

    /// Put the leg at `x_m` at rest with the brake closed and the drive
    /// re-initialised (*not ready* → *switch on disabled*, faults cleared).
    pub fn place(&mut self, x_m: f64) {
        self.x_m = x_m;
        self.v_mps = 0.0;
        self.state = DriveState::SwitchOnDisabled;
        self.fault = None;
        self.last_cw = 0;
        self.power_off();
        self.brake.release();
        self.brake.engage(x_m);
        self.demand.hold(x_m);
        self.fe_m = 0.0;
        self.theta_q_last = self.theta_quantized();
        self.i2t_a2s = 0.0;
        self.bus = DcBus::new(&self.p.cfg.inverter);
    }

    // ---- Controlword / statusword -------------------------------------

    /// Write the controlword (CiA 402 object 0x6040). Commands that are not
    /// allowed in the present state are ignored, as a drive does.
    pub fn set_controlword(&mut self, cw: u16) {
        let cmd = cia402::decode(cw, self.last_cw);
        self.last_cw = cw;
        let cleared = self.fault_cause_cleared();
        let Some(next) = cia402::transition(self.state, cmd, cleared) else {
            return;
        };
        match next {
            DriveState::OperationEnabled => self.enter_operation(),
            DriveState::QuickStopActive => {
                let decel = self.p.hot.quick_stop_decel;
                let (x, v) = if self.mode == OperationMode::Csp {
                    (self.demand.pos_m, self.demand.vel_mps)
                } else {
                    (self.x_m, self.p.leg_speed_mps(self.w_meas))
                };
                self.demand.start_ramp(x, v, decel);
                self.ramp_s = 0.0;
            }
            DriveState::SwitchOnDisabled if cmd == Command::FaultReset => {
                self.fault = None;
                self.i2t_a2s = 0.0;
            }
            _ => self.power_off(),
        }
        self.state = next;
    }

    /// Statusword (CiA 402 object 0x6041).
    pub fn statusword(&self) -> u16 {
        let mut w = self.state.status_bits() | sw::REMOTE;
        if self.bus.v >= self.p.hot.undervoltage_v {
            w |= sw::VOLTAGE_ENABLED;
        }
        if self.warning() {
            w |= sw::WARNING;
        }
        if self.internal_limit() {
            w |= sw::INTERNAL_LIMIT;
        }
        if self.state == DriveState::OperationEnabled && self.mode == OperationMode::Csp {
            w |= sw::FOLLOWING_COMMAND;
        }
        if self.following_error_m().abs() > self.p.hot.fe_limit_m
            || self.fault == Some(DriveFault::FollowingError)
        {
            w |= sw::FOLLOWING_ERROR;
        }
        w
    }

    /// Select the mode of operation (object 0x6060). Takes effect at once;
    /// the demand restarts from the actual position.
    pub fn set_mode(&mut self, mode: OperationMode) {
        self.mode = mode;
        self.demand.hold(self.x_m);
        self.fe_m = 0.0;
        self.target_vel_mps = 0.0;
        self.target_iq_a = 0.0;
    }

    /// CSP setpoint: a new leg length (clamped to the software limits when
    /// they are enabled). Ignored unless *operation enabled*; always feeds
    /// the command watchdog.
    pub fn set_target_position_m(&mut self, leg_m: f64) {
        self.set_target_position_over_m(leg_m, self.frame_s);
    }

    /// CSP setpoint reached `segment_s` from now (the frame period for
    /// [`Self::set_target_position_m`]; the servo process ends segments on
    /// the frame grid). Otherwise the same.
    pub fn set_target_position_over_m(&mut self, leg_m: f64, segment_s: f64) {
        // A NaN or infinite setpoint is no setpoint: ignored, and it does
        // not feed the command watchdog.
        if !leg_m.is_finite() {
            return;
        }
        self.since_setpoint_s = 0.0;
        if self.state != DriveState::OperationEnabled || self.mode != OperationMode::Csp {
            return;
        }
        let mut target = leg_m;
        if self.p.cfg.faults.software_limits_enabled {
            target = leg_m.clamp(self.p.limits.min_m, self.p.limits.max_m);
        }
        self.limit_clamped = target != leg_m;
        let vmax = self.p.leg_speed_mps(self.p.max_speed_rad_s);
        self.demand.set_target(target, segment_s.max(1e-4), vmax);
    }

    /// CSV target leg speed, m/s.
    pub fn set_target_velocity_mps(&mut self, v: f64) {
        self.since_setpoint_s = 0.0;
        self.target_vel_mps = v;
    }

    /// CST target q current, A (limited to the peak current).
    pub fn set_target_current_a(&mut self, iq: f64) {
        self.since_setpoint_s = 0.0;
        self.target_iq_a = iq.clamp(-self.p.i_max_a, self.p.i_max_a);
    }

    /// Set the rectified mains voltage feeding this drive's DC bus (0 =
    /// mains lost; fault injection).
    pub fn set_mains_voltage_v(&mut self, v: f64) {
        self.bus.mains_v = v.max(0.0);
    }

    /// Add `iq_a` to the q current at once, as a winding short or a gate
    /// fault would (fault injection for the hardware current trip).
    pub fn inject_current_spike_a(&mut self, iq_a: f64) {
        self.motor.iq_a += iq_a;
    }

    /// Set the DC-bus voltage directly (fault injection).
    pub fn set_dc_bus_v(&mut self, v: f64) {
        self.bus.v = v.max(0.0);
    }

    // ---- Physics --------------------------------------------------------

    /// One current-loop substep of everything except the leg's equation of
    /// motion; returns the drive-train force on the leg (screw, brake, hard
    /// stop), N. The caller then calls [`Self::integrate`].
    pub(crate) fn substep_force(&mut self) -> f64 {
        let dt = self.p.dt_s;
        self.substep += 1;
        // Loop ticks from countdowns (no integer division per substep).
        let speed_tick = self.speed_count == 0;
        let position_tick = self.position_count == 0;
        self.speed_count = if speed_tick {
            self.p.speed_div - 1
        } else {
            self.speed_count - 1
        };
        self.position_count = if position_tick {
            self.p.position_div - 1
        } else {
            self.position_count - 1
        };
        self.since_setpoint_s += dt;
        let w_true = self.v_mps * self.p.k_rad_per_m;

        // Measurements at the start of the substep: the encoder is read at
        // the speed-loop rate (position ticks are a subset of speed ticks).
        let t_speed = self.p.hot.t_speed;
        let t_position = self.p.hot.t_position;
        let theta_q = if speed_tick {
            let th = self.theta_quantized();
            self.w_meas = (th - self.theta_q_last) * self.p.hot.inv_speed_period;
            self.theta_q_last = th;
            th
        } else {
            self.theta_q_last
        };
        // Monitoring at the speed-loop rate; the hardware current trip
        // every substep.
        if speed_tick {
            self.monitor(t_speed);
        } else if self.motor.magnitude_sq_a2() > self.p.hot.overcurrent_sq && self.torque_enabled()
        {
            self.raise(DriveFault::Overcurrent);
        }
        let torque_on = self.torque_enabled();

        if torque_on {
            if position_tick {
                // Setpoints are latched and the demand advanced at the
                // position-loop rate; the following error is sampled here.
                if self.demand_active() {
                    self.demand.advance(t_position);
                    self.fe_m = self.demand.pos_m - self.x_m;
                } else {
                    self.demand.hold(self.x_m);
                    self.fe_m = 0.0;
                }
                self.w_ref = match (self.mode, self.stopping()) {
                    (OperationMode::Csv, false) => self.target_vel_mps * self.p.k_rad_per_m,
                    _ => {
                        let k = self.p.k_rad_per_m;
                        let th_dem = (self.demand.pos_m - self.p.stop_m.0) * k;
                        position_loop(&self.p, th_dem, self.demand.vel_mps * k, theta_q)
                    }
                };
            }
            if speed_tick {
                let t = t_speed;
                self.iq_ref = match (self.mode, self.stopping()) {
                    (OperationMode::Cst, false) => self.target_iq_a,
                    _ => self.spd.step(&self.p, self.w_ref, self.w_meas, t),
                };
            }
            let vmax = DriveParams::voltage_limit_v(self.bus.v);
            let we = self.p.pole_pairs * self.w_meas;
            self.v_next = self.cur.step(
                &self.p,
                self.iq_ref,
                self.motor.id_a,
                self.motor.iq_a,
                we,
                vmax,
            );
            // The voltages computed from this substep's samples take effect
            // in the next one (one-period computation delay).
            let (vd, vq) = self.v_applied;
            self.motor.step(&self.p, vd, vq, self.p.pole_pairs * w_true);
            self.v_applied = self.v_next;
            self.power_sum_w += vd * self.motor.id_a + vq * self.motor.iq_a;
            self.torque_nm = self.motor.torque_nm(&self.p);
        } else {
            if position_tick {
                self.demand.hold(self.x_m);
                self.fe_m = 0.0;
            }
        }

        let i2 = self.motor.magnitude_sq_a2();
        self.i2_sum_a2 += i2;
        self.peak_i2_a2 = self.peak_i2_a2.max(i2);
        // DC bus (R·C ≈ 0.56 ms) and I²t integrate at the speed-loop rate
        // with the mean inverter power and the i²·dt of its substeps (the
        // sums scaled once per period, not once per substep).
        if self.speed_count == 0 {
            let h = &self.p.hot;
            let inv_bus_v = self.bus.inv_v();
            let p_inv = self.power_sum_w * h.power_mean_scale;
            self.bus.step(h, p_inv, inv_bus_v, t_speed);
            self.i2t_a2s = (self.i2t_a2s + self.i2_sum_a2 * dt - h.i_rated_sq_t_speed).max(0.0);
            self.power_sum_w = 0.0;
            self.i2_sum_a2 = 0.0;
        }

        let f_screw = screw_force_n(&self.p, self.torque_nm, self.v_mps);
        let f_brake = self.brake.force_n(&self.p, self.x_m, self.v_mps);
        f_screw + f_brake + stop_force_n(&self.p, self.x_m, self.v_mps)
    }

    /// Advance the leg by one substep with acceleration `a` (semi-implicit
    /// Euler).
    #[inline]
    pub(crate) fn integrate(&mut self, a_mps2: f64) {
        self.v_mps += a_mps2 * self.p.dt_s;
        self.x_m += self.v_mps * self.p.dt_s;
    }

    /// One substep of this axis alone, its leg carrying a point mass
    /// `load_mass_kg` and an external force `load_force_n` (positive = pushing
    /// the leg shorter, e.g. a weight on a vertical leg).
    pub fn step_isolated(&mut self, load_mass_kg: f64, load_force_n: f64) {
        let f = self.substep_force();
        let a = (f - load_force_n) / (self.p.axis_mass_kg + load_mass_kg);
        self.integrate(a);
    }

    // ---- Internals ----------------------------------------------------

    /// Encoder reading, rad (rounded to whole counts; a cast instead of
    /// `f64::round`, which is a library call on baseline x86-64).
    #[inline]
    fn theta_quantized(&self) -> f64 {
        let counts = (self.x_m - self.p.stop_m.0) * self.p.k_rad_per_m * self.p.hot.counts_per_rad;
        let n = if counts >= 0.0 {
            (counts + 0.5) as i64
        } else {
            (counts - 0.5) as i64
        };
        n as f64 * self.p.encoder_rad
    }

    fn torque_enabled(&self) -> bool {
        match self.state {
            DriveState::OperationEnabled | DriveState::QuickStopActive => true,
            DriveState::FaultReactionActive => matches!(self.reaction, FaultReaction::Ramp(_)),
            _ => false,
        }
    }

    /// The demand generator drives the position loop (CSP or any ramp).
    fn demand_active(&self) -> bool {
        self.mode == OperationMode::Csp || self.stopping()
    }

    /// Quick stop or fault-reaction ramp in progress.
    fn stopping(&self) -> bool {
        matches!(
            self.state,
            DriveState::QuickStopActive | DriveState::FaultReactionActive
        )
    }

    fn enter_operation(&mut self) {
        self.cur.reset();
        self.spd.reset();
        self.motor = Pmsm::default();
        self.v_next = (0.0, 0.0);
        self.v_applied = (0.0, 0.0);
        self.w_ref = 0.0;
        self.iq_ref = 0.0;
        self.demand.hold(self.x_m);
        self.fe_m = 0.0;
        self.since_setpoint_s = 0.0;
        self.brake.release();
    }

    fn power_off(&mut self) {
        // PWM off: the currents collapse through the freewheel diodes.
        self.motor = Pmsm::default();
        self.torque_nm = 0.0;
        self.cur.reset();
        self.spd.reset();
        self.v_next = (0.0, 0.0);
        self.v_applied = (0.0, 0.0);
        self.iq_ref = 0.0;
        self.w_ref = 0.0;
        self.brake.engage(self.x_m);
    }

    fn fault_cause_cleared(&self) -> bool {
        match self.fault {
            Some(DriveFault::DcBusUndervoltage | DriveFault::DcBusOvervoltage) => {
                self.bus.in_range(&self.p.hot)
            }
            _ => true,
        }
    }

    fn raise(&mut self, code: DriveFault) {
        if matches!(
            self.state,
            DriveState::FaultReactionActive | DriveState::Fault
        ) {
            return;
        }
        self.fault = Some(code);
        self.reaction = code.reaction(self.p.hot.quick_stop_decel, self.p.hot.fault_decel);
        self.state = DriveState::FaultReactionActive;
        self.ramp_s = 0.0;
        match self.reaction {
            FaultReaction::PowerOff => {
                self.power_off();
                self.state = DriveState::Fault;
            }
            FaultReaction::Ramp(decel) => {
                // Start from the actual motion when the demand is no longer
                // credible, else from the demand (smoother).
                let from_actual =
                    matches!(code, DriveFault::FollowingError | DriveFault::EndOfStroke);
                let (x, v) = if from_actual {
                    (self.x_m, self.p.leg_speed_mps(self.w_meas))
                } else {
                    (self.demand.pos_m, self.demand.vel_mps)
                };
                self.demand.start_ramp(x, v, decel);
            }
        }
    }

    /// Fault detection and the end of stopping ramps.
    fn monitor(&mut self, dt: f64) {
        // The thresholds read here (not a copy of all the hot constants).
        let h = Thresholds::of(&self.p.hot);
        let powered = matches!(
            self.state,
            DriveState::SwitchedOn | DriveState::OperationEnabled | DriveState::QuickStopActive
        );
        let torque = self.torque_enabled();
        if self.bus.v > h.overvoltage_v {
            self.raise(DriveFault::DcBusOvervoltage);
        } else if powered && self.bus.v < h.undervoltage_v {
            self.raise(DriveFault::DcBusUndervoltage);
        }
        if torque && self.motor.magnitude_sq_a2() > h.overcurrent_sq {
            self.raise(DriveFault::Overcurrent);
        }
        if torque && self.i2t_a2s > h.i2t_budget {
            self.raise(DriveFault::Overload);
        }
        let active = matches!(
            self.state,
            DriveState::OperationEnabled | DriveState::QuickStopActive
        );
        if active {
            let (lo, hi) = self.p.switch_m;
            let v = self.p.leg_speed_mps(self.w_meas);
            let out = (self.x_m > hi && v > 0.0) || (self.x_m < lo && v < 0.0);
            if out {
                self.raise(DriveFault::EndOfStroke);
            }
            if self.demand_active() && self.fe_m.abs() > h.fe_limit_m {
                self.raise(DriveFault::FollowingError);
            }
        }
        if self.state == DriveState::OperationEnabled && self.since_setpoint_s > self.timeout_s {
            self.raise(DriveFault::CommandTimeout);
        }
        // Ramps: brake once stopped (or after a generous time limit).
        if self.stopping() {
            self.ramp_s += dt;
            let decel = match (self.state, self.reaction) {
                (DriveState::FaultReactionActive, FaultReaction::Ramp(d)) => d,
                _ => h.quick_stop_decel,
            };
            let stopped = self.demand.vel_mps == 0.0
                && self.p.leg_speed_mps(self.w_meas).abs() < h.standstill_mps;
            let overdue = self.ramp_s > 1.0 + 2.0 / decel;
            if stopped || overdue {
                self.power_off();
                self.state = if self.state == DriveState::FaultReactionActive {
                    DriveState::Fault
                } else {
                    DriveState::SwitchOnDisabled
                };
            }
        }
    }

    fn warning(&self) -> bool {
        let (lo, hi) = self.p.switch_m;
        self.i2t_a2s > 0.8 * self.p.hot.i2t_budget || self.x_m > hi || self.x_m < lo
    }

    fn internal_limit(&self) -> bool {
        self.torque_enabled()
            && (self.cur.saturated
                || self.spd.saturated
                || self.limit_clamped
                || self.demand.speed_limited)
    }

    // ---- Accessors ----------------------------------------------------

    /// Drive parameters derived from the config.
    pub fn params(&self) -> &DriveParams {
        &self.p
    }

    /// CiA 402 state.
    pub fn state(&self) -> DriveState {
        self.state
    }

    /// Mode of operation.
    pub fn mode(&self) -> OperationMode {
        self.mode
    }

    /// The latched fault, if any (cleared by a successful fault reset).
    pub fn fault(&self) -> Option<DriveFault> {
        self.fault
    }

    /// Fault reason code (CiA emergency code, 0 = none).
    pub fn fault_code(&self) -> u16 {
        self.fault.map_or(0, DriveFault::code)
    }

    /// Actual leg length, m.
    pub fn position_m(&self) -> f64 {
        self.x_m
    }

    /// Actual leg speed, m/s.
    pub fn velocity_mps(&self) -> f64 {
        self.v_mps
    }

    /// Interpolated position demand, m.
    pub fn demand_m(&self) -> f64 {
        self.demand.pos_m
    }

    /// Interpolated demand velocity, m/s.
    pub fn demand_velocity_mps(&self) -> f64 {
        self.demand.vel_mps
    }

    /// Following error: interpolated demand − actual, m, sampled at the
    /// last position-loop tick (what the drive reports as *following error
    /// actual value*, 0x60F4; 0 unless the position loop is closed).
    pub fn following_error_m(&self) -> f64 {
        if self.torque_enabled() && self.demand_active() {
            self.fe_m
        } else {
            0.0
        }
    }

    /// Largest current magnitude |i_dq| since the last call, A
    /// (amplitude-invariant: phase-current peak); the overcurrent trip
    /// compares the same magnitude with `servo.faults.overcurrent_a`.
    pub fn take_peak_current_a(&mut self) -> f64 {
        let peak = self.peak_i2_a2.sqrt();
        self.peak_i2_a2 = 0.0;
        peak
    }

    /// q current, A (amplitude-invariant: phase-current peak).
    pub fn iq_a(&self) -> f64 {
        self.motor.iq_a
    }

    /// d current, A.
    pub fn id_a(&self) -> f64 {
        self.motor.id_a
    }

    /// q-current reference from the speed loop, A.
    pub fn iq_ref_a(&self) -> f64 {
        self.iq_ref
    }

    /// Voltages being applied `(v_d, v_q)`, V.
    pub fn voltage_dq_v(&self) -> (f64, f64) {
        self.v_applied
    }

    /// The current loop hit the inverter voltage limit in the last substep.
    pub fn voltage_saturated(&self) -> bool {
        self.cur.saturated
    }

    /// Measured motor speed, rad/s.
    pub fn motor_speed_rad_s(&self) -> f64 {
        self.w_meas
    }

    /// Electromagnetic torque, N·m.
    pub fn torque_nm(&self) -> f64 {
        self.torque_nm
    }

    /// DC-bus voltage, V.
    pub fn dc_bus_v(&self) -> f64 {
        self.bus.v
    }

    /// Holding brake closed.
    pub fn brake_engaged(&self) -> bool {
        self.brake.engaged
    }

    /// End-of-stroke switches `(low, high)` actuated.
    pub fn limit_switches(&self) -> (bool, bool) {
        let (lo, hi) = self.p.switch_m;
        (self.x_m < lo, self.x_m > hi)
    }

    /// I²t accumulator as a fraction of the overload budget (1 = trip).
    pub fn i2t_fraction(&self) -> f64 {
        self.i2t_a2s / self.p.hot.i2t_budget
    }

    /// Time since the last setpoint, s.
    pub fn since_setpoint_s(&self) -> f64 {
        self.since_setpoint_s
    }

    /// Substeps run since construction.
    pub fn substeps(&self) -> u64 {
        self.substep
    }
}
