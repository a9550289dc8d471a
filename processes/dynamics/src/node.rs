//! The dynamics process (`hexacue node dynamics`): woken by each driver
//! input, it steps [`Bicycle`] one frame and publishes the vehicle motion at
//! once. A lost frame costs the simulated world one step; it never steps
//! twice to catch up.

use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::{DriverInput, StageKind, VehicleMotion};
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::stage::Transform;
use hexacue_runtime::RuntimeError;

use crate::Bicycle;

/// Options of `hexacue node dynamics`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NodeArgs {
    /// Options every process takes.
    #[command(flatten)]
    pub process: ProcessArgs,
}

/// The dynamics process: the bicycle and its ports.
#[derive(Debug)]
pub struct DynamicsNode {
    started: Started,
    ports: Transform<DriverInput, VehicleMotion>,
    bicycle: Bicycle,
}

impl DynamicsNode {
    /// Join the graph and open the ports (the process is then `ready`).
    pub fn new(cfg: Config, args: &NodeArgs) -> anyhow::Result<Self> {
        let bicycle = Bicycle::new(&cfg.dynamics)?;
        let mut started = start(cfg, &args.process, StageKind::Dynamics)?;
        let ports = Transform::create(&started)?;
        started.ready()?;
        Ok(DynamicsNode {
            started,
            ports,
            bicycle,
        })
    }

    /// One wake-up of the loop.
    pub fn frame(&mut self) -> Result<(), RuntimeError> {
        let bicycle = &mut self.bicycle;
        self.ports.frame(&mut self.started, &mut |f| {
            bicycle.step(&f.value, FRAME_PERIOD_S)
        })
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

/// `hexacue node dynamics`.
pub fn run(cfg: Config, args: &NodeArgs) -> anyhow::Result<()> {
    DynamicsNode::new(cfg, args)?.run()
}
