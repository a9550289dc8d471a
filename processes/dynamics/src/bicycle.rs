//! [`Bicycle`]: the per-frame API around the model — input sanitizing, the
//! rider's hands and legs (`rider.rs`), adaptive RK4 substepping
//! (`integrate.rs`), the fall state machine (`fall.rs`) and the head-motion
//! output.

use hexacue_common::config::dynamics::{DynamicsConfig, OutputFrame};
use hexacue_common::wire::{DriverInput, VehicleMotion};

use crate::error::DynamicsError;
use crate::fall::Falls;
use crate::integrate::advance;
use crate::model::{eval_any, ix, Controls, Params, Phase, Vector};
use crate::near::Anchors;
use crate::output::{kinematics, motion, reference_force};
use crate::rider::{Rider, Steering};
use crate::state::{BicycleState, Derived, EnergyAccount, RideStatus};

/// Longest frame integrated in one call; longer `dt_s` is clamped (and counted), s.
pub const MAX_DT_S: f64 = 0.1;

/// At rest, lateral velocity, yaw rate, lean and lean rate below this are
/// set to exactly 0 (m/s, rad/s, rad): their exponential decay would
/// otherwise go on forever, through subnormal numbers (slow arithmetic),
/// and keep the at-rest frame from being skipped.
pub const REST_SNAP: f64 = 1e-12;

/// Grip use (share of a tyre's friction circle) from which the tyres count
/// as sliding in [`RideStatus::sliding`].
pub const SLIDING_GRIP_USE: f64 = 0.95;

/// Counters of sanitized inputs. Each offending field counts once per call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InputFaults {
    /// NaN or infinite input fields (replaced by 0), also non-finite
    /// [`BicycleState`] fields given to [`Bicycle::set_state`].
    pub non_finite: u64,
    /// Finite fields outside their range (clamped): |steer| above the limit,
    /// negative or excessive torque, brake outside 0 … 1, negative speed in
    /// [`Bicycle::set_state`].
    pub out_of_range: u64,
    /// `dt_s` not finite or ≤ 0 (frame skipped) or above [`MAX_DT_S`] (clamped).
    pub bad_dt: u64,
    /// Frames whose integration produced a non-finite state (discarded; the
    /// state is kept). Never seen with a validated config.
    pub rejected_steps: u64,
}

impl InputFaults {
    /// Sum of all counters.
    pub fn total(&self) -> u64 {
        self.non_finite + self.out_of_range + self.bad_dt + self.rejected_steps
    }
}

/// The bicycle dynamics: one instance per simulated rider.
#[derive(Debug, Clone)]
pub struct Bicycle {
    params: Params,
    frame: OutputFrame,
    x: Vector,
    controls: Controls,
    rider: Rider,
    steering: Steering,
    falls: Falls,
    phase: Phase,
    state: BicycleState,
    status: RideStatus,
    motion: VehicleMotion,
    faults: InputFaults,
    substeps: u32,
}

impl Bicycle {
    /// Validate `cfg` and build a bicycle at rest at the origin, heading +x.
    pub fn new(cfg: &DynamicsConfig) -> Result<Self, DynamicsError> {
        cfg.validate()?;
        let params = Params::new(cfg);
        let controls = Controls::new(&params, 0.0, 0.0, 0.0);
        let mut b = Bicycle {
            params,
            frame: cfg.output_frame,
            x: Vector::zeros(),
            controls,
            rider: Rider::new(&cfg.rider),
            steering: Steering::new(&cfg.steering),
            falls: Falls::new(&cfg.fall),
            phase: Phase::Riding,
            state: BicycleState::default(),
            status: RideStatus::default(),
            motion: VehicleMotion::default(),
            faults: InputFaults::default(),
            substeps: 0,
        };
        b.refresh(0.0);
        Ok(b)
    }

    /// Advance one frame of `dt_s` (normally 0.02 s) and return the motion
    /// at the rider's head at the end of the frame.
    ///
    /// The handlebar moves toward the steering input (lag, rate limit); the
    /// pedal torque asks for a rear-wheel torque, delivered up to the
    /// rider's available power over the speed and the rear tyre's grip.
    /// RK4 then runs in equal substeps with these held, as many as
    /// max(⌈dt/max_substep_s⌉, ⌈dt·|λ_max(u)|/stability_factor⌉) from the
    /// frame-start state (see [`Bicycle::substeps`] and docs/dynamics.md):
    /// one at cruising speed, up to 3 just above the low-speed blend with
    /// the defaults. Last, the rider's W′ balance and the fall state machine
    /// advance. After a capsize the inputs are ignored until the rider rides
    /// on. The result depends only on the state, `input` and `dt_s`.
    pub fn step(&mut self, input: &DriverInput, dt_s: f64) -> VehicleMotion {
        let (steer, torque, brake) = self.sanitize(input);
        let dt = if !dt_s.is_finite() || dt_s <= 0.0 {
            self.faults.bad_dt += 1;
            0.0
        } else if dt_s > MAX_DT_S {
            self.faults.bad_dt += 1;
            MAX_DT_S
        } else {
            dt_s
        };
        let riding = self.phase == Phase::Riding;
        let handlebar = self.steering.update(if riding { steer } else { 0.0 }, dt);
        let (torque, brake) = if riding { (torque, brake) } else { (0.0, 0.0) };
        let power = self.rider.available_power_w();
        self.controls =
            self.controls
                .with_input(&self.params, handlebar, torque, brake, power, self.phase);
        self.substeps = 0;
        let work_before = self.x[ix::E_RIDER];
        // The frame's transcendental functions, anchored at its start (near.rs).
        let mut anchors = Anchors::default();
        if dt > 0.0 {
            let (x, n) = advance(&self.params, &self.x, &self.controls, dt, &mut anchors);
            self.substeps = n;
            if x.iter().all(|v| v.is_finite()) {
                self.x = x;
            } else {
                self.faults.rejected_steps += 1;
            }
        }
        let mean_power = if dt > 0.0 {
            (self.x[ix::E_RIDER] - work_before) / dt
        } else {
            0.0
        };
        if dt > 0.0 && self.x[ix::U] == 0.0 {
            let tiny = [ix::V, ix::R, ix::PHI, ix::PHI_DOT]
                .iter()
                .all(|&i| self.x[i].abs() < REST_SNAP);
            if tiny {
                for i in [ix::V, ix::R, ix::PHI, ix::PHI_DOT] {
                    self.x[i] = 0.0;
                }
            }
        }
        if dt > 0.0 {
            self.rider.after_frame(mean_power, dt);
            let next = self
                .falls
                .after_frame(self.phase, &self.params, &mut self.x, dt);
            if next != self.phase {
                // A new phase starts with fresh anchors (the state may have been set).
                anchors = Anchors::default();
                self.phase = next;
                self.controls.phase = next;
                if next != Phase::Riding {
                    (self.controls.drive_n, self.controls.brake) = (0.0, 0.0);
                }
            }
        }
        self.refresh_with(&mut anchors, mean_power);
        self.motion
    }

    /// The current state.
    pub fn state(&self) -> &BicycleState {
        &self.state
    }

    /// What the rider is doing: phase (riding, fallen, down), falls so far,
    /// handlebar angle, drive and power, grip use and slide.
    pub fn status(&self) -> &RideStatus {
        &self.status
    }

    /// Energy accounts since construction, [`Bicycle::reset`] or
    /// [`Bicycle::set_state`].
    pub fn energy(&self) -> EnergyAccount {
        EnergyAccount::from_vector(&self.x)
    }

    /// Kinetic energy of the planar motion ½m(u² + v²) + ½I_z(φ)·r², with
    /// the yaw inertia of the leaned bicycle I_z(φ) = I_z + m·h²·sin²φ, J.
    pub fn kinetic_energy_j(&self) -> f64 {
        let s = &self.state;
        let p = &self.params;
        let sin = s.lean_rad.sin();
        let iz = p.iz + p.mh2 * sin * sin;
        0.5 * p.m * (s.speed_mps * s.speed_mps + s.lateral_velocity_mps * s.lateral_velocity_mps)
            + 0.5 * iz * s.yaw_rate_rad_s * s.yaw_rate_rad_s
    }

    /// Replace the state (tests, initial conditions). Pitch, pitch rate and
    /// bounce are recomputed from the distance; non-finite fields become 0
    /// and a negative speed becomes 0 (both counted in [`Bicycle::faults`]).
    /// The bicycle is ridden (a fall in progress ends), the energy accounts
    /// start again from 0.
    pub fn set_state(&mut self, s: BicycleState) {
        let (x, non_finite, negative) = s.to_vector();
        let extra = [s.steer_rad, s.anaerobic_used_j];
        self.faults.non_finite += extra.iter().filter(|v| !v.is_finite()).count() as u64;
        self.faults.non_finite += non_finite;
        self.faults.out_of_range += u64::from(negative);
        self.x = x;
        let steer = if s.steer_rad.is_finite() {
            s.steer_rad
                .clamp(-self.params.steer_max, self.params.steer_max)
        } else {
            0.0
        };
        self.steering.set(steer);
        self.rider.set_used_j(s.anaerobic_used_j);
        self.ride_on();
        self.refresh(0.0);
    }

    /// Back to rest at the origin with no input and a fresh rider; the fault
    /// and fall counters are kept.
    pub fn reset(&mut self) {
        self.x = Vector::zeros();
        self.steering.set(0.0);
        self.rider.set_used_j(0.0);
        self.ride_on();
        self.controls = Controls::new(&self.params, 0.0, 0.0, 0.0);
        self.refresh(0.0);
    }

    /// After a fall (or at any time): stand the bicycle up at rest where it
    /// is, handlebar straight, and ride on. Position, heading, distance, the
    /// rider's W′ and the counters are kept.
    pub fn restart(&mut self) {
        for i in [ix::U, ix::V, ix::R, ix::PHI, ix::PHI_DOT] {
            self.x[i] = 0.0;
        }
        self.steering.set(0.0);
        self.ride_on();
        self.refresh(0.0);
    }

    /// The motion returned by the last [`Bicycle::step`] (or of the current
    /// state with the last input after `new`, `set_state`, `reset`).
    pub fn motion(&self) -> VehicleMotion {
        self.motion
    }

    /// Counters of sanitized inputs and rejected steps.
    pub fn faults(&self) -> &InputFaults {
        &self.faults
    }

    /// RK4 substeps taken by the last [`Bicycle::step`]: 0 if it skipped
    /// the frame (bad `dt_s`), if nothing moved (at rest with a derivative
    /// of exactly zero, so the state is unchanged) or before the first step.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Frame of the output specific force and angular velocity.
    pub fn output_frame(&self) -> OutputFrame {
        self.frame
    }

    fn ride_on(&mut self) {
        self.phase = Phase::Riding;
        self.falls.clear();
        self.controls = self.controls.with_input(
            &self.params,
            self.steering.angle_rad(),
            0.0,
            0.0,
            self.rider.available_power_w(),
            Phase::Riding,
        );
    }

    fn refresh(&mut self, mean_power_w: f64) {
        self.refresh_with(&mut Anchors::default(), mean_power_w);
    }

    /// State, status and motion at the current state from one evaluation.
    fn refresh_with(&mut self, anchors: &mut Anchors, mean_power_w: f64) {
        let e = eval_any(&self.params, &self.x, &self.controls, anchors);
        let k = kinematics(&self.params, &self.x, &e);
        let d = Derived {
            pitch_rad: k.pitch_rad,
            pitch_rate_rad_s: k.pitch_rate_rad_s,
            bounce_m: k.bounce_m,
            lateral_velocity_mps: k.lateral_velocity_mps,
            yaw_rate_rad_s: k.yaw_rate_rad_s,
            steer_rad: self.steering.angle_rad(),
            anaerobic_used_j: self.rider.used_j(),
        };
        self.state = BicycleState::from_vector(&self.x, d);
        self.status = RideStatus {
            phase: self.phase,
            falls: self.falls.count,
            steer_rad: self.steering.angle_rad(),
            drive_force_n: e.drive_n,
            rider_power_w: mean_power_w,
            available_power_w: self.rider.available_power_w(),
            grip_use: e.grip_use,
            sliding: e.grip_use >= SLIDING_GRIP_USE,
            lean_at_limit_s: self.falls.at_limit_s,
            reference_force_mps2: reference_force(&k),
        };
        self.motion = motion(&self.x, &k, self.frame);
    }

    fn sanitize(&mut self, input: &DriverInput) -> (f64, f64, f64) {
        let (steer_max, torque_max) = (self.params.steer_max, self.params.torque_max);
        let steer = self.clamp_field(input.steer_rad, -steer_max, steer_max);
        let torque = self.clamp_field(input.pedal_torque_nm, 0.0, torque_max);
        let brake = self.clamp_field(input.brake, 0.0, 1.0);
        (steer, torque, brake)
    }

    fn clamp_field(&mut self, v: f64, lo: f64, hi: f64) -> f64 {
        if !v.is_finite() {
            self.faults.non_finite += 1;
            0.0
        } else if v < lo || v > hi {
            self.faults.out_of_range += 1;
            v.clamp(lo, hi)
        } else {
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bike() -> Bicycle {
        Bicycle::new(&DynamicsConfig::default()).expect("default config")
    }

    #[test]
    fn bad_inputs_are_sanitized_and_counted() {
        let mut b = bike();
        let m = b.step(
            &DriverInput {
                steer_rad: f64::NAN,
                pedal_torque_nm: -5.0,
                brake: 2.0,
            },
            0.02,
        );
        assert_eq!(b.faults().non_finite, 1);
        assert_eq!(b.faults().out_of_range, 2);
        assert!(m.specific_force_mps2.iter().all(|v| v.is_finite()));
        b.step(
            &DriverInput {
                steer_rad: 3.0,
                pedal_torque_nm: f64::INFINITY,
                brake: f64::NAN,
            },
            0.02,
        );
        assert_eq!(b.faults().non_finite, 3);
        assert_eq!(b.faults().out_of_range, 3);
        assert_eq!(b.faults().total(), 6);
    }

    #[test]
    fn bad_dt_is_skipped_or_clamped_and_counted() {
        let mut b = bike();
        let go = DriverInput {
            pedal_torque_nm: 40.0,
            ..DriverInput::default()
        };
        b.step(&go, f64::NAN);
        b.step(&go, -0.02);
        b.step(&go, 0.0);
        assert_eq!(b.state().speed_mps, 0.0, "no time passed");
        assert_eq!(b.faults().bad_dt, 3);
        b.step(&go, 10.0);
        assert_eq!(b.faults().bad_dt, 4);
        let v = b.state().speed_mps;
        // 40 N·m / 0.34 m on 85 kg ≈ 1.38 m/s² minus rolling: ≈ 0.13 m/s in 0.1 s.
        assert!(v > 0.05 && v < 0.2, "clamped to MAX_DT_S: {v}");
    }

    #[test]
    fn set_state_recomputes_and_sanitizes() {
        let mut b = bike();
        b.set_state(BicycleState {
            speed_mps: -3.0,
            heading_rad: f64::INFINITY,
            pitch_rad: 1.0,
            bounce_m: 5.0,
            ..BicycleState::default()
        });
        let s = *b.state();
        assert_eq!(s.speed_mps, 0.0);
        assert_eq!(s.heading_rad, 0.0);
        assert_eq!(s.pitch_rad, 0.0, "derived from level ground");
        assert_eq!(s.bounce_m, 0.0, "derived from level ground");
        assert_eq!(b.faults().non_finite, 1);
        assert_eq!(b.faults().out_of_range, 1);
    }

    #[test]
    fn reset_returns_to_rest() {
        let mut b = bike();
        let go = DriverInput {
            steer_rad: 0.1,
            pedal_torque_nm: 30.0,
            brake: 0.0,
        };
        for _ in 0..100 {
            b.step(&go, 0.02);
        }
        assert!(b.state().speed_mps > 1.0);
        b.reset();
        assert_eq!(*b.state(), BicycleState::default());
        assert_eq!(
            b.motion().specific_force_mps2[2],
            hexacue_common::constants::GRAVITY_MPS2
        );
    }
}
