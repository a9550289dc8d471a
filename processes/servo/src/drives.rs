//! [`ServoDrives`]: the six axes, the coupled load and the actual pose.

use std::cell::Cell;

use hexacue_common::config::servo::ServoConfig;
use hexacue_common::wire::{ServoFeedback, ENABLE_ON, ENABLE_RESET};
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use nalgebra::Vector6;

use crate::cia402::{controlword, DriveState};
use crate::load::CoupledLoad;
use crate::params::{DriveParams, LegLimits};
use crate::{ServoAxis, ServoError};

/// Six servo axes carrying one rigid body. See the crate overview.
#[derive(Debug, Clone)]
pub struct ServoDrives {
    axes: [ServoAxis; 6],
    load: CoupledLoad,
    rig: StewartPlatform,
    cfg: ServoConfig,
    frame_s: f64,
    dt_s: f64,
    carry_s: f64,
    substep: u64,
    load_div: u64,
    load_count: u64,
    /// Forward kinematics of the legs, computed when asked for
    /// ([`ServoDrives::actual_pose`]): the servo process never needs it.
    pose: Cell<Pose>,
    /// The legs moved since `pose` was computed.
    pose_due: Cell<bool>,
    fk_failures: Cell<u64>,
    group_stop_enabled: bool,
}

impl ServoDrives {
    /// Build the drives for `platform` with setpoints every `frame_s`
    /// seconds (normally [`hexacue_common::constants::FRAME_PERIOD_S`]). The
    /// legs start at the neutral length, brakes closed, every axis in
    /// *switch on disabled*; call [`Self::power_up`] next.
    pub fn new(
        cfg: &ServoConfig,
        platform: StewartPlatform,
        frame_s: f64,
    ) -> Result<Self, ServoError> {
        cfg.validate()?;
        if !(1e-3..=1.0).contains(&frame_s) {
            return Err(ServoError::FramePeriod { frame_s });
        }
        let limits = LegLimits {
            min_m: platform.leg_min_m(),
            max_m: platform.leg_max_m(),
        };
        let axis_mass = DriveParams::new(cfg, limits, 0.0).axis_mass_kg;
        let mut load = CoupledLoad::new(&cfg.load, axis_mass);
        let neutral = [platform.neutral_leg_length_m(); 6];
        load.update(&platform, &neutral, &[0.0; 6], 0.0)?;
        // Speed gains designed for the mean diagonal of the body's leg-space
        // mass matrix at neutral.
        let nominal = load.body_leg_mass().diagonal().mean();
        let axes =
            std::array::from_fn(|_| ServoAxis::new(cfg, limits, nominal, frame_s, neutral[0]));
        let dt_s = 1.0 / cfg.control.current_loop_hz;
        let load_div = (cfg.control.current_loop_hz / cfg.control.load_update_hz).round() as u64;
        Ok(ServoDrives {
            axes,
            pose: Cell::new(load.pose()),
            pose_due: Cell::new(false),
            load,
            rig: platform,
            cfg: cfg.clone(),
            frame_s,
            dt_s,
            carry_s: 0.0,
            substep: 0,
            load_div: load_div.max(1),
            load_count: 0,
            fk_failures: Cell::new(0),
            group_stop_enabled: cfg.faults.group_stop_on_fault,
        })
    }

    /// Place the legs at rest at `initial_legs_m` (brakes closed, drives
    /// re-initialised) and enable every axis through the CiA 402 sequence
    /// *shutdown → switch on → enable operation*. Each axis then holds its
    /// actual position until the first setpoint.
    pub fn power_up(&mut self, initial_legs_m: &[f64; 6]) -> Result<(), ServoError> {
        for (i, &l) in initial_legs_m.iter().enumerate() {
            let (lo, hi) = self.axes[i].params().stop_m;
            if !(l.is_finite() && l > lo && l < hi) {
                return Err(ServoError::InitialLeg {
                    axis: i,
                    leg_m: l,
                    min_m: lo,
                    max_m: hi,
                });
            }
        }
        for (axis, &l) in self.axes.iter_mut().zip(initial_legs_m) {
            axis.place(l);
        }
        // Cold start of FK from neutral: the kinematics converge from there
        // anywhere in the workspace.
        let mut load = self.load.clone();
        load.reset_pose();
        load.update(&self.rig, initial_legs_m, &[0.0; 6], 0.0)?;
        self.load = load;
        self.pose.set(self.load.pose());
        self.pose_due.set(false);
        self.carry_s = 0.0;
        for cw in [
            controlword::SHUTDOWN,
            controlword::SWITCH_ON,
            controlword::ENABLE_OPERATION,
        ] {
            self.set_controlword_all(cw);
        }
        for (i, axis) in self.axes.iter().enumerate() {
            if axis.state() != DriveState::OperationEnabled {
                return Err(ServoError::EnableFailed {
                    axis: i,
                    state: axis.state().name(),
                    fault_code: axis.fault_code(),
                });
            }
        }
        Ok(())
    }

    /// Hand every axis a new setpoint (leg lengths, m) now: each starts a
    /// linear segment towards it lasting one frame. Setpoints may arrive at
    /// any time; each one also feeds the command watchdog.
    pub fn set_setpoint(&mut self, legs_m: &[f64; 6]) {
        for (axis, &l) in self.axes.iter_mut().zip(legs_m) {
            axis.set_target_position_m(l);
        }
    }

    /// Hand every axis a new setpoint reached `segment_s` from now (the
    /// servo process ends each segment on the frame grid,
    /// [`crate::realtime`]).
    pub fn set_setpoint_over(&mut self, legs_m: &[f64; 6], segment_s: f64) {
        for (axis, &l) in self.axes.iter_mut().zip(legs_m) {
            axis.set_target_position_over_m(l, segment_s);
        }
    }

    /// Advance the emulation by `elapsed_s` of wall-clock or simulated time:
    /// as many 62.5 µs substeps as fit, the remainder carried to the next
    /// call. Returns the number of substeps run.
    pub fn advance(&mut self, elapsed_s: f64) -> u64 {
        let total = self.carry_s + elapsed_s.max(0.0);
        let n = (total / self.dt_s + 1e-6).floor();
        self.carry_s = (total - n * self.dt_s).max(0.0);
        let n = n as u64;
        for _ in 0..n {
            self.substep_all();
        }
        if n > 0 {
            self.pose_due.set(true);
        }
        n
    }

    /// One frame: hand over `setpoint_legs_m` if there is one (`None` = no
    /// setpoint arrived this frame, which the command watchdog counts), then
    /// advance by `dt_s`; returns the drives' feedback at the end of it.
    pub fn step_frame(&mut self, setpoint_legs_m: Option<&[f64; 6]>, dt_s: f64) -> ServoFeedback {
        if let Some(sp) = setpoint_legs_m {
            self.set_setpoint(sp);
        }
        self.advance(dt_s);
        self.feedback()
    }

    fn substep_all(&mut self) {
        if self.load_count == 0 {
            self.load_count = self.load_div;
            let legs = self.actual_legs_m();
            let vel = self.actual_velocities_mps();
            let dt = self.load_div as f64 * self.dt_s;
            if self.load.update(&self.rig, &legs, &vel, dt).is_err() {
                self.fk_failures.set(self.fk_failures.get() + 1);
            }
        }
        self.load_count -= 1;
        let mut f = Vector6::zeros();
        for (fi, axis) in f.iter_mut().zip(self.axes.iter_mut()) {
            *fi = axis.substep_force();
        }
        let a = self.load.accelerations(&f);
        for (axis, ai) in self.axes.iter_mut().zip(a.iter()) {
            axis.integrate(*ai);
        }
        // Faults are raised at the speed-loop rate (overcurrent excepted, one
        // substep later at most): look for them at that rate too.
        if self.group_stop_enabled && self.substep.is_multiple_of(2) {
            self.group_stop();
        }
        self.substep += 1;
    }

    /// A fault on one axis quick-stops the others that are still enabled.
    fn group_stop(&mut self) {
        let faulted = self.axes.iter().any(|a| {
            matches!(
                a.state(),
                DriveState::FaultReactionActive | DriveState::Fault
            )
        });
        if faulted {
            for axis in &mut self.axes {
                if axis.state() == DriveState::OperationEnabled {
                    axis.set_controlword(controlword::QUICK_STOP);
                }
            }
        }
    }

    /// Forward kinematics of the actual legs, warm-started from the last
    /// pose, if the legs moved since.
    fn refresh_pose(&self) {
        if !self.pose_due.replace(false) {
            return;
        }
        let legs = self.actual_legs_m();
        match self.rig.forward(&legs, &self.pose.get()) {
            Ok(p) => self.pose.set(p),
            Err(_) => self.fk_failures.set(self.fk_failures.get() + 1),
        }
    }

    /// Each axis's largest current magnitude since the last call, A.
    pub fn take_peak_currents_a(&mut self) -> [f64; 6] {
        std::array::from_fn(|i| self.axes[i].take_peak_current_a())
    }

    /// Feedback as published to the rest of the graph.
    pub fn feedback(&self) -> ServoFeedback {
        let mut fb = ServoFeedback::default();
        for (i, a) in self.axes.iter().enumerate() {
            fb.actual_leg_m[i] = a.position_m();
            fb.actual_velocity_mps[i] = a.velocity_mps();
            fb.iq_a[i] = a.iq_a();
            fb.following_error_m[i] = a.following_error_m();
            fb.statusword[i] = a.statusword();
            fb.fault_code[i] = a.fault_code();
        }
        fb
    }

    /// Actual platform pose: forward kinematics of the actual legs at the
    /// end of the last [`Self::advance`] (warm-started).
    pub fn actual_pose(&self) -> Pose {
        self.refresh_pose();
        self.pose.get()
    }

    /// Actual leg lengths, m.
    pub fn actual_legs_m(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.axes[i].position_m())
    }

    /// Actual leg speeds, m/s.
    pub fn actual_velocities_mps(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.axes[i].velocity_mps())
    }

    /// Axis `i` (0..6; panics beyond).
    pub fn axis(&self, i: usize) -> &ServoAxis {
        &self.axes[i]
    }

    /// Axis `i`, mutable (mode, targets, fault injection).
    pub fn axis_mut(&mut self, i: usize) -> &mut ServoAxis {
        &mut self.axes[i]
    }

    /// Write the controlword of axis `i`.
    pub fn set_controlword(&mut self, i: usize, cw: u16) {
        self.axes[i].set_controlword(cw);
    }

    /// Write the same controlword to every axis.
    pub fn set_controlword_all(&mut self, cw: u16) {
        for a in &mut self.axes {
            a.set_controlword(cw);
        }
    }

    /// Statusword of axis `i`.
    pub fn statusword(&self, i: usize) -> u16 {
        self.axes[i].statusword()
    }

    /// Fault reset (a 0 → 1 edge of controlword bit 7) on every axis in
    /// *fault*; they go to *switch on disabled* unless the fault cause
    /// persists. Other axes are left alone.
    pub fn reset_faults(&mut self) {
        for a in &mut self.axes {
            if a.state() == DriveState::Fault {
                a.set_controlword(controlword::DISABLE_VOLTAGE);
                a.set_controlword(controlword::FAULT_RESET);
                a.set_controlword(controlword::DISABLE_VOLTAGE);
            }
        }
    }

    /// Set the mains voltage of every drive's rectifier (0 = power cut).
    pub fn set_mains_voltage_v(&mut self, v: f64) {
        for a in &mut self.axes {
            a.set_mains_voltage_v(v);
        }
    }

    /// True when every axis is in *operation enabled*.
    pub fn all_enabled(&self) -> bool {
        self.axes
            .iter()
            .all(|a| a.state() == DriveState::OperationEnabled)
    }

    /// Follow a leg command's enable request
    /// ([`LegCommand::enable`](hexacue_common::wire::LegCommand)): `ENABLE_ON`
    /// walks every axis through the CiA 402 start-up to "operation enabled"
    /// (a drive in fault stays in fault); `ENABLE_RESET` first resets the
    /// drives' faults (the fault-reset edge); `ENABLE_OFF` switches them off
    /// ("switch on disabled"; a drive in fault stays there). A no-op when
    /// already there.
    pub fn follow_enable(&mut self, code: u32) {
        let (enable, reset) = match code {
            ENABLE_ON => (true, false),
            ENABLE_RESET => (true, true),
            _ => (false, false),
        };
        let any = |d: &ServoDrives, f: fn(DriveState) -> bool| (0..6).any(|i| f(d.axis(i).state()));
        if enable {
            if self.all_enabled() {
                return;
            }
            if any(self, |s| s == DriveState::Fault) {
                if !reset {
                    return;
                }
                self.reset_faults();
            }
            for cw in [
                controlword::SHUTDOWN,
                controlword::SWITCH_ON,
                controlword::ENABLE_OPERATION,
            ] {
                self.set_controlword_all(cw);
            }
        } else if any(self, |s| {
            s != DriveState::SwitchOnDisabled && s != DriveState::Fault
        }) {
            self.set_controlword_all(controlword::DISABLE_VOLTAGE);
        }
    }

    /// The coupled load model (pose, leg-space mass, static forces).
    pub fn load(&self) -> &CoupledLoad {
        &self.load
    }

    /// The configuration the drives were built from.
    pub fn config(&self) -> &ServoConfig {
        &self.cfg
    }

    /// The platform geometry.
    pub fn platform(&self) -> &StewartPlatform {
        &self.rig
    }

    /// Emulated time since construction, s.
    pub fn time_s(&self) -> f64 {
        self.substep as f64 * self.dt_s
    }

    /// Frame (setpoint) period, s.
    pub fn frame_s(&self) -> f64 {
        self.frame_s
    }

    /// Physics substep (current-loop period), s.
    pub fn substep_s(&self) -> f64 {
        self.dt_s
    }

    /// Forward-kinematics failures so far (the previous pose was kept).
    pub fn fk_failures(&self) -> u64 {
        self.refresh_pose();
        self.fk_failures.get()
    }
}
