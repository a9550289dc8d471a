//! The offline chain: scenario → dynamics → washout → kinematics (→ servo),
//! in lock-step, one 20 ms frame per [`Chain::step`]. Deterministic: the same
//! config and scenario give the same records bit for bit.

use anyhow::{Context, Result};
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::{DriverInput, ServoFeedback, VehicleMotion};
use hexacue_common::Pose;
use hexacue_dynamics::Bicycle;
use hexacue_input::{Scenario, ScenarioFrame};
use hexacue_kinematics::StewartPlatform;
use hexacue_servo::ServoDrives;
use hexacue_washout::{Washout, WashoutOutput};

/// Everything computed in one frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameRecord {
    /// Time at the start of the frame, s.
    pub t_s: f64,
    /// Driver input (zero for vehicle-motion scenarios).
    pub driver: DriverInput,
    /// Vehicle motion fed to the washout.
    pub motion: VehicleMotion,
    /// Washout output: commanded pose, felt specific force, tuning.
    pub washout: WashoutOutput,
    /// Commanded leg lengths, m.
    pub legs_m: [f64; 6],
    /// The servo emulator's state at the end of the frame (`None` with `--no-servo`).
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

/// The lock-step chain.
pub struct Chain {
    scenario: Scenario,
    bicycle: Option<Bicycle>,
    washout: Washout,
    platform: StewartPlatform,
    servo: Option<ServoDrives>,
    frame: u64,
}

impl Chain {
    /// Build the dynamics, washout and kinematics from `cfg` (no servo
    /// emulator: see [`Chain::with_servo`]).
    pub fn new(cfg: &Config, scenario: Scenario) -> Result<Chain> {
        let platform = StewartPlatform::new(&cfg.kinematics)
            .context("building the platform from [kinematics]")?;
        let bicycle = match scenario.kind() {
            hexacue_input::ScenarioKind::Driver => {
                Some(Bicycle::new(&cfg.dynamics).context("building the bicycle from [dynamics]")?)
            }
            hexacue_input::ScenarioKind::Motion => None,
        };
        let washout = Washout::new(&cfg.washout, platform.clone(), FRAME_PERIOD_S)
            .context("building the washout from [washout]")?;
        Ok(Chain {
            scenario,
            bicycle,
            washout,
            platform,
            servo: None,
            frame: 0,
        })
    }

    /// Add the servo emulator: powered up at the neutral pose, it follows
    /// the leg commands and reports actual legs, currents and states.
    pub fn with_servo(mut self, cfg: &Config) -> Result<Chain> {
        let mut drives = ServoDrives::new(&cfg.servo, self.platform.clone(), FRAME_PERIOD_S)
            .context("building the servo emulator from [servo]")?;
        drives
            .power_up(&self.platform.inverse(&Pose::NEUTRAL))
            .context("enabling the servo drives")?;
        self.servo = Some(drives);
        Ok(self)
    }

    /// The platform model used for inverse kinematics.
    pub fn platform(&self) -> &StewartPlatform {
        &self.platform
    }

    /// The scenario being played.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The bicycle dynamics (`None` for vehicle-motion scenarios).
    pub fn bicycle(&self) -> Option<&Bicycle> {
        self.bicycle.as_ref()
    }

    /// Advance one frame.
    pub fn step(&mut self) -> FrameRecord {
        // Time from the frame count (no accumulated rounding).
        let t_s = self.frame as f64 * FRAME_PERIOD_S;
        self.frame += 1;
        let (driver, motion) = match self.scenario.sample(t_s) {
            ScenarioFrame::Driver(d) => {
                let m = match self.bicycle.as_mut() {
                    Some(b) => b.step(&d, FRAME_PERIOD_S),
                    None => VehicleMotion::default(),
                };
                (d, m)
            }
            ScenarioFrame::Motion(m) => (DriverInput::default(), m),
        };
        let washout = self
            .washout
            .step(&motion.specific_force_mps2, &motion.angular_velocity_rad_s);
        let legs_m = self.platform.inverse(&washout.pose);
        let servo = self.servo.as_mut().map(|d| {
            let feedback = d.step_frame(Some(&legs_m), FRAME_PERIOD_S);
            ServoRecord {
                feedback,
                state: std::array::from_fn(|i| d.axis(i).state().code()),
                actual_pose: d.actual_pose(),
            }
        });
        FrameRecord {
            t_s,
            driver,
            motion,
            washout,
            legs_m,
            servo,
        }
    }
}
