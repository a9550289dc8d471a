//! The chain of the graph in one process: scenario → dynamics → washout →
//! safety supervisor → servo emulator (or ideal drives), in lock-step, one
//! 20 ms frame per [`Chain::step`]. `hexacue sim`, the tests and the
//! benches all run this one type, so the offline simulator shows what the
//! graph would do: the same plausibility guard as the washout process, the
//! same supervisor (limits, rejections, states) between the washout and the
//! drives, the same enable handshake with the drives. Deterministic: the
//! same config and scenario give the same records bit for bit.
//!
//! Unlike the graph, the chain starts engaged at the neutral pose (drives
//! powered up there, the supervisor asked to engage on the first frame),
//! so a ride's first second is not spent on the park-to-neutral ramp.

use anyhow::{Context, Result};
use hexacue_common::cia402::DriveState;
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::plausibility::MotionGuard;
use hexacue_common::wire::{ControlCommand, DriverInput, ServoFeedback, VehicleMotion};
use hexacue_common::Pose;
use hexacue_dynamics::Bicycle;
use hexacue_input::{Scenario, ScenarioFrame, ScenarioKind};
use hexacue_kinematics::supervisor::{Supervisor, SupervisorInput, SupervisorOutput};
use hexacue_kinematics::StewartPlatform;
use hexacue_servo::ServoDrives;
use hexacue_washout::{Washout, WashoutOutput};

/// CiA 402 statuswords of an axis in "operation enabled" and "switch on
/// disabled" (the one definition: [`hexacue_common::cia402`]).
const SW_OPERATION_ENABLED: u16 = DriveState::OperationEnabled.status_bits();
const SW_SWITCH_ON_DISABLED: u16 = DriveState::SwitchOnDisabled.status_bits();

/// Everything computed in one frame.
#[derive(Debug, Clone, Copy)]
pub struct FrameRecord {
    /// Time at the start of the frame, s.
    pub t_s: f64,
    /// Driver input (zero for vehicle-motion scenarios).
    pub driver: DriverInput,
    /// Vehicle motion fed to the washout (after the plausibility guard).
    pub motion: VehicleMotion,
    /// The guard replaced this frame's motion by the last good one.
    pub motion_rejected: bool,
    /// Washout output: commanded pose, felt specific force, tuning.
    pub washout: WashoutOutput,
    /// Leg lengths of the washout's pose (what the supervisor was asked
    /// for), m.
    pub legs_m: [f64; 6],
    /// What the supervisor sent to the drives.
    pub command: SupervisorOutput,
    /// The servo emulator's state at the end of the frame (`None` with ideal
    /// drives).
    pub servo: Option<ServoRecord>,
}

/// What the servo emulator reports at the end of a frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct ServoRecord {
    /// Actual legs, velocities, q-currents, following errors, statuswords, fault codes.
    pub feedback: ServoFeedback,
    /// CiA 402 state code per axis (see `hexacue_servo::cia402::DriveState::code`).
    pub state: [u8; 6],
    /// Actual platform pose: forward kinematics of the actual legs.
    pub actual_pose: Pose,
}

/// What carries the platform.
#[derive(Debug)]
enum Drives {
    /// Perfect drives: the actual legs are the commanded ones, at once.
    Ideal,
    /// The servo-drive emulator.
    Emulated(Box<ServoDrives>),
}

/// The chain's first half: scenario, bicycle dynamics, plausibility guard,
/// washout. It needs nothing from the second half, so a long ride can run
/// the halves on two threads ([`Chain::into_halves`]).
pub struct Front {
    scenario: Scenario,
    bicycle: Option<Bicycle>,
    guard: MotionGuard,
    washout: Washout,
    frame: u64,
    /// Per-frame wall time of `Washout::step`, ns (when asked for with
    /// [`Chain::time_washout`]).
    washout_ns: Option<Vec<u32>>,
}

/// What the first half hands the second, one frame.
#[derive(Debug, Clone, Copy)]
pub struct Cue {
    t_s: f64,
    driver: DriverInput,
    motion: VehicleMotion,
    motion_rejected: bool,
    washout: WashoutOutput,
}

/// The chain's second half: inverse kinematics, safety supervisor, drives.
pub struct Back {
    platform: StewartPlatform,
    supervisor: Supervisor,
    drives: Drives,
    feedback: ServoFeedback,
}

/// The lock-step chain.
pub struct Chain {
    front: Front,
    back: Back,
}

impl Chain {
    /// Build the dynamics, washout and supervisor from `cfg`, with ideal
    /// drives (see [`Chain::with_servo`]).
    pub fn new(cfg: &Config, scenario: Scenario) -> Result<Chain> {
        let platform = StewartPlatform::new(&cfg.kinematics)
            .context("building the platform from [kinematics]")?;
        let bicycle = match scenario.kind() {
            ScenarioKind::Driver => {
                Some(Bicycle::new(&cfg.dynamics).context("building the bicycle from [dynamics]")?)
            }
            ScenarioKind::Motion => None,
        };
        let washout = Washout::new(&cfg.washout, platform.clone(), FRAME_PERIOD_S)
            .context("building the washout from [washout]")?
            .with_input_bounds(cfg.plausibility);
        let mut supervisor = Supervisor::new(&cfg.graph, platform.clone())
            .context("building the supervisor from [graph.supervisor]")?;
        supervisor.control(ControlCommand::Engage);
        let neutral = platform.inverse(&Pose::NEUTRAL);
        Ok(Chain {
            front: Front {
                scenario,
                bicycle,
                guard: MotionGuard::new(cfg.plausibility),
                washout,
                frame: 0,
                washout_ns: None,
            },
            back: Back {
                platform,
                supervisor,
                drives: Drives::Ideal,
                feedback: ServoFeedback {
                    actual_leg_m: neutral,
                    statusword: [SW_OPERATION_ENABLED; 6],
                    ..ServoFeedback::default()
                },
            },
        })
    }

    /// The two halves, to run on two threads: feed every [`Front::step`]'s
    /// cue to [`Back::step`] in order, then [`Chain::from_halves`]. The
    /// records are the same as [`Chain::step`]'s, bit for bit.
    pub fn into_halves(self) -> (Front, Back) {
        (self.front, self.back)
    }

    /// The chain again, from its halves.
    pub fn from_halves(front: Front, back: Back) -> Chain {
        Chain { front, back }
    }

    /// Measure the wall time of every frame's `Washout::step` (room for
    /// `frames` frames reserved now): the cue benchmark's compute time.
    /// Two clock reads a frame; off by default.
    pub fn time_washout(&mut self, frames: usize) {
        self.front.washout_ns = Some(Vec::with_capacity(frames));
    }

    /// The measured washout times, ns per frame (empty unless
    /// [`Chain::time_washout`] was called).
    pub fn washout_ns(&self) -> &[u32] {
        self.front.washout_ns.as_deref().unwrap_or(&[])
    }

    /// Carry the platform on the servo emulator instead of ideal drives:
    /// powered up at the neutral pose, it follows the supervisor's leg
    /// commands and reports actual legs, currents and states.
    pub fn with_servo(mut self, cfg: &Config) -> Result<Chain> {
        let b = &mut self.back;
        let mut drives = ServoDrives::new(&cfg.servo, b.platform.clone(), FRAME_PERIOD_S)
            .context("building the servo emulator from [servo]")?;
        drives
            .power_up(&b.platform.inverse(&Pose::NEUTRAL))
            .context("enabling the servo drives")?;
        b.feedback = drives.feedback();
        b.drives = Drives::Emulated(Box::new(drives));
        Ok(self)
    }

    /// The platform model used for inverse kinematics.
    pub fn platform(&self) -> &StewartPlatform {
        &self.back.platform
    }

    /// The scenario being played.
    pub fn scenario(&self) -> &Scenario {
        &self.front.scenario
    }

    /// The bicycle dynamics (`None` for vehicle-motion scenarios).
    pub fn bicycle(&self) -> Option<&Bicycle> {
        self.front.bicycle.as_ref()
    }

    /// The washout (its counters).
    pub fn washout(&self) -> &Washout {
        &self.front.washout
    }

    /// The washout, e.g. to inject a solver failure in a test.
    pub fn washout_mut(&mut self) -> &mut Washout {
        &mut self.front.washout
    }

    /// The safety supervisor (state, counters).
    pub fn supervisor(&self) -> &Supervisor {
        &self.back.supervisor
    }

    /// The supervisor, for control requests (e.g. an e-stop in a test).
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.back.supervisor
    }

    /// Frames whose vehicle motion the plausibility guard replaced.
    pub fn motion_rejected(&self) -> u64 {
        self.front.guard.rejected()
    }

    /// Advance one frame.
    pub fn step(&mut self) -> FrameRecord {
        let cue = self.front.step();
        self.back.step(&cue)
    }
}

impl Front {
    /// Advance one frame: the vehicle's motion and the washout's cue.
    pub fn step(&mut self) -> Cue {
        // Time from the frame count (no accumulated rounding).
        let t_s = self.frame as f64 * FRAME_PERIOD_S;
        self.frame += 1;
        let (driver, raw) = match self.scenario.sample(t_s) {
            ScenarioFrame::Driver(d) => {
                let m = match self.bicycle.as_mut() {
                    Some(b) => b.step(&d, FRAME_PERIOD_S),
                    None => VehicleMotion::default(),
                };
                (d, m)
            }
            ScenarioFrame::Motion(m) => (DriverInput::default(), m),
        };
        let rejected_before = self.guard.rejected();
        let motion = self.guard.admit(&raw);
        let started = self.washout_ns.is_some().then(std::time::Instant::now);
        let washout = self
            .washout
            .step(&motion.specific_force_mps2, &motion.angular_velocity_rad_s);
        if let (Some(t0), Some(times)) = (started, self.washout_ns.as_mut()) {
            times.push(u32::try_from(t0.elapsed().as_nanos()).unwrap_or(u32::MAX));
        }
        Cue {
            t_s,
            driver,
            motion,
            motion_rejected: self.guard.rejected() > rejected_before,
            washout,
        }
    }
}

impl Back {
    /// Carry one frame's cue to the drives.
    pub fn step(&mut self, cue: &Cue) -> FrameRecord {
        let washout = cue.washout;
        let legs_m = self.platform.inverse(&washout.pose);
        let command = self.supervisor.check(&SupervisorInput {
            frames: 1,
            command: Some(&washout.pose),
            missed: 0,
            feedback: Some(&self.feedback),
            feedback_lost: false,
        });
        let servo = match &mut self.drives {
            Drives::Ideal => {
                let sw = if command.enable {
                    SW_OPERATION_ENABLED
                } else {
                    SW_SWITCH_ON_DISABLED
                };
                if command.enable {
                    self.feedback.actual_leg_m = command.legs_m;
                    self.feedback.actual_velocity_mps = command.velocity_mps;
                } else {
                    self.feedback.actual_velocity_mps = [0.0; 6];
                }
                self.feedback.statusword = [sw; 6];
                None
            }
            Drives::Emulated(d) => {
                d.follow_enable(command.enable_code());
                let setpoint = command.enable.then_some(&command.legs_m);
                self.feedback = d.step_frame(setpoint, FRAME_PERIOD_S);
                Some(ServoRecord {
                    feedback: self.feedback,
                    state: std::array::from_fn(|i| d.axis(i).state().code()),
                    actual_pose: d.actual_pose(),
                })
            }
        };
        FrameRecord {
            t_s: cue.t_s,
            driver: cue.driver,
            motion: cue.motion,
            motion_rejected: cue.motion_rejected,
            washout,
            legs_m,
            command,
            servo,
        }
    }
}
