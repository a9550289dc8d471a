//! The washout process (`hexacue node washout`): woken by each vehicle-motion
//! frame, it steps [`Washout`] and publishes the platform pose command at
//! once. An implausible frame (`[plausibility]`, or not finite) is counted
//! (status `rejected`) and replaced by the last good one.

use anyhow::Context;
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::plausibility::MotionGuard;
use hexacue_common::wire::{PlatformCommand, StageKind, VehicleMotion};
use hexacue_kinematics::StewartPlatform;
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::stage::Transform;
use hexacue_runtime::RuntimeError;

use crate::Washout;

/// Options of `hexacue node washout`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NodeArgs {
    /// Options every process takes.
    #[command(flatten)]
    pub process: ProcessArgs,
}

/// The washout process: the washout and its ports.
#[derive(Debug)]
pub struct WashoutNode {
    started: Started,
    ports: Transform<VehicleMotion, PlatformCommand>,
    washout: Washout,
    guard: MotionGuard,
}

impl WashoutNode {
    /// Join the graph and open the ports (the process is then `ready`).
    pub fn new(cfg: Config, args: &NodeArgs) -> anyhow::Result<Self> {
        let platform = StewartPlatform::new(&cfg.kinematics)
            .context("building the platform from [kinematics]")?;
        let washout = Washout::new(&cfg.washout, platform, FRAME_PERIOD_S)?
            .with_input_bounds(cfg.plausibility);
        let guard = MotionGuard::new(cfg.plausibility);
        let mut started = start(cfg, &args.process, StageKind::Washout)?;
        let ports = Transform::create(&started)?;
        started.ready()?;
        Ok(WashoutNode {
            started,
            ports,
            washout,
            guard,
        })
    }

    /// One wake-up of the loop.
    pub fn frame(&mut self) -> Result<(), RuntimeError> {
        let (washout, guard) = (&mut self.washout, &mut self.guard);
        self.ports.frame(&mut self.started, &mut |f| {
            let m = guard.admit(&f.value);
            washout
                .step(&m.specific_force_mps2, &m.angular_velocity_rad_s)
                .pose
                .into()
        })?;
        let rejected = self.guard.rejected();
        if rejected != self.started.status.status().rejected {
            // Logged at the first and then every 100th, not per frame.
            if let Some(e) = self.guard.last_error().filter(|_| rejected % 100 == 1) {
                tracing::warn!(rejected, error = %e, "implausible vehicle motion replaced by the last good frame");
            }
            self.started.status.status_mut().rejected = rejected;
        }
        Ok(())
    }

    /// Samples this process has loaned and sent so far (its data topic and
    /// its status topic); iceoryx2 makes one allocation per loan.
    pub fn samples_sent(&self) -> u64 {
        self.ports.published() + self.started.status.published()
    }

    /// Run until a termination request.
    pub fn run(mut self) -> anyhow::Result<()> {
        while self.started.keep_running()? {
            self.frame()?;
        }
        self.started.stopping();
        Ok(())
    }
}

/// `hexacue node washout`.
pub fn run(cfg: Config, args: &NodeArgs) -> anyhow::Result<()> {
    WashoutNode::new(cfg, args)?.run()
}
