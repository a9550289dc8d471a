//! The washout process (`hexacue node washout`): woken by each vehicle-motion
//! frame, it steps [`Washout`] and publishes the platform pose command at
//! once. An implausible frame (`[plausibility]`, or not finite) is counted
//! (status `rejected`) and replaced by the last good one.
//!
//! After the pose command it publishes what it used on `washout_tuning`
//! (fuzzy inputs, parameters, felt force; polled, no notification), then
//! answers the live-parameter service (`washout/params`, see
//! [`hexacue_runtime::params`]): a change is validated like the config file
//! and swapped in whole between two frames, the filter states carried over
//! ([`Washout::continue_from`]), and announced on `washout_params`.

use anyhow::Context;
use hexacue_common::config::washout::WashoutMode;
use hexacue_common::config::{Config, ConfigError};
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::plausibility::MotionGuard;
use hexacue_common::wire::{
    get_text, put_text, FrameHeader, ParamChange, ParamOp, ParamRequest, ParamResponse,
    PlatformCommand, StageKind, Topic, VehicleMotion, WashoutTuning,
};
use hexacue_kinematics::StewartPlatform;
use hexacue_runtime::params::ParamServer;
use hexacue_runtime::ports::FramePublisher;
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::stage::Transform;
use hexacue_runtime::RuntimeError;

use crate::{Washout, WashoutOutput};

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
    tuning_pub: FramePublisher<WashoutTuning>,
    change_pub: FramePublisher<ParamChange>,
    params: ParamServer,
    washout: Washout,
    platform: StewartPlatform,
    guard: MotionGuard,
    /// The frame just computed: header, output, motion replaced.
    last: Option<(FrameHeader, WashoutOutput, bool)>,
    last_seq: u64,
    generation: u64,
    /// MPC fallbacks seen so far (for the log).
    mpc_fallbacks_logged: u64,
}

/// Why a live-parameter request was refused.
#[derive(Debug, thiserror::Error)]
enum Refused {
    #[error("{0}")]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Washout(#[from] crate::WashoutError),
    #[error("{0}")]
    Other(String),
}

impl WashoutNode {
    /// Join the graph and open the ports (the process is then `ready`).
    pub fn new(cfg: Config, args: &NodeArgs) -> anyhow::Result<Self> {
        let platform = StewartPlatform::new(&cfg.kinematics)
            .context("building the platform from [kinematics]")?;
        let washout = build(&cfg, &platform)?;
        let guard = MotionGuard::new(cfg.plausibility);
        let mut started = start(cfg, &args.process, StageKind::Washout)?;
        let ports = Transform::create(&started)?;
        let g = &started.graph;
        let tuning_pub = FramePublisher::create_named(g, WashoutTuning::SERVICE, 0, None)?;
        let change_pub = FramePublisher::create_named(g, ParamChange::SERVICE, 1, None)?;
        let params = ParamServer::create(g)?;
        started.ready()?;
        Ok(WashoutNode {
            started,
            ports,
            tuning_pub,
            change_pub,
            params,
            washout,
            platform,
            guard,
            last: None,
            last_seq: 0,
            generation: 0,
            mpc_fallbacks_logged: 0,
        })
    }

    /// One wake-up of the loop.
    pub fn frame(&mut self) -> Result<(), RuntimeError> {
        let (washout, guard, last) = (&mut self.washout, &mut self.guard, &mut self.last);
        self.ports.frame(&mut self.started, &mut |f| {
            let before = guard.rejected();
            let m = guard.admit(&f.value);
            let out = washout.step(&m.specific_force_mps2, &m.angular_velocity_rad_s);
            *last = Some((f.header, out, guard.rejected() > before));
            out.pose.into()
        })?;
        if let Some((h, out, rejected)) = self.last.take() {
            self.last_seq = h.seq;
            let t = &out.tuning;
            self.tuning_pub.publish(
                h.seq,
                h.origin_time_ns,
                WashoutTuning {
                    dl: t.dl,
                    al: t.al,
                    lfsf_mps2: t.lfsf,
                    w_hpf_d_rad_s: t.w_hpf_d_rad_s,
                    w_lpf_d_rad_s: t.w_lpf_d_rad_s,
                    w_hpf_theta_rad_s: t.w_hpf_theta_rad_s,
                    k: t.k,
                    tilt_rate_limit_rad_s: t.tilt_rate_limit_rad_s,
                    platform_specific_force_mps2: out.platform_specific_force_mps2,
                    mode: mode_code(self.washout.mode()),
                    motion_rejected: u32::from(rejected),
                    params_generation: self.generation,
                },
            )?;
            // The next frame's fuzzy inputs, now that this one has gone out.
            self.washout.prepare_next();
            if let Some(m) = self.washout.mpc_stats() {
                // Logged at the first fallback and then every 100th.
                if m.fallbacks > self.mpc_fallbacks_logged && m.fallbacks % 100 == 1 {
                    tracing::warn!(
                        fallbacks = m.fallbacks,
                        solves = m.solves,
                        max_solve_ms = m.max_solve_s * 1e3,
                        "mpc solve failed or ran over its budget: the frame got the classical output"
                    );
                }
                self.mpc_fallbacks_logged = m.fallbacks;
            }
        }
        let rejected = self.guard.rejected();
        if rejected != self.started.status.status().rejected {
            // Logged at the first and then every 100th, not per frame.
            if let Some(e) = self.guard.last_error().filter(|_| rejected % 100 == 1) {
                tracing::warn!(rejected, error = %e, "implausible vehicle motion replaced by the last good frame");
            }
            self.started.status.status_mut().rejected = rejected;
        }
        self.serve_params()
    }

    /// Answer pending live-parameter requests (between two frames).
    fn serve_params(&mut self) -> Result<(), RuntimeError> {
        let mut change: Option<Box<ParamChange>> = None;
        let (cfg, washout, platform) = (&mut self.started.cfg, &mut self.washout, &self.platform);
        let (generation, last_seq) = (&mut self.generation, self.last_seq);
        self.params
            .serve(|req: &ParamRequest, resp: &mut ParamResponse| {
                let text = get_text(&req.text, req.len);
                let result = match ParamOp::from_code(req.op) {
                    Some(ParamOp::Get) => Ok(false),
                    Some(op @ (ParamOp::Set | ParamOp::Replace)) => {
                        apply(cfg, washout, platform, op, &text).map(|()| true)
                    }
                    None => Err(Refused::Other(format!("unknown request code {}", req.op))),
                };
                if let Ok(true) = result {
                    *generation += 1;
                    tracing::info!(
                        generation = *generation,
                        after_seq = last_seq,
                        "live washout parameters changed"
                    );
                    let mut c = Box::<ParamChange>::default();
                    c.generation = *generation;
                    c.last_seq = last_seq;
                    c.op = req.op;
                    c.len = put_text(&mut c.text, &text);
                    change = Some(c);
                }
                resp.generation = *generation;
                resp.last_seq = last_seq;
                match result {
                    Ok(_) => {
                        resp.accepted = 1;
                        let section = cfg
                            .section_toml("washout")
                            .unwrap_or_else(|e| format!("# {e}\n"));
                        resp.len = put_text(&mut resp.text, &section);
                    }
                    Err(e) => {
                        resp.accepted = 0;
                        resp.len = put_text(&mut resp.text, &e.to_string());
                    }
                }
            })?;
        if let Some(c) = change {
            self.change_pub.publish(c.generation, 0, *c)?;
        }
        Ok(())
    }

    /// Samples this process has loaned and sent so far (its data topics and
    /// its status topic); iceoryx2 makes one allocation per loan.
    pub fn samples_sent(&self) -> u64 {
        self.ports.published()
            + self.tuning_pub.sent()
            + self.change_pub.sent()
            + self.started.status.published()
    }

    /// The washout section in force.
    pub fn config(&self) -> &Config {
        &self.started.cfg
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

/// [`WashoutTuning::mode`] code of a mode.
pub fn mode_code(mode: WashoutMode) -> u32 {
    match mode {
        WashoutMode::Fixed => 1,
        WashoutMode::Fuzzy => 2,
        WashoutMode::Mpc => 3,
    }
}

fn build(cfg: &Config, platform: &StewartPlatform) -> Result<Washout, crate::WashoutError> {
    Ok(
        Washout::new(&cfg.washout, platform.clone(), FRAME_PERIOD_S)?
            .with_input_bounds(cfg.plausibility)
            .with_mpc_budget(cfg.washout.mpc.budget_ms),
    )
}

/// Validate `text` against the config in force and swap the whole
/// `[washout]` section in; the filter states carry over.
fn apply(
    cfg: &mut Config,
    washout: &mut Washout,
    platform: &StewartPlatform,
    op: ParamOp,
    text: &str,
) -> Result<(), Refused> {
    let next = match op {
        ParamOp::Set => {
            let sets: Vec<String> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .map(String::from)
                .collect();
            if sets.is_empty() {
                return Err(Refused::Other("no key=value given".into()));
            }
            if let Some(bad) = sets.iter().find(|s| !s.starts_with("washout.")) {
                return Err(Refused::Other(format!(
                    "--set {bad}: only keys under washout. can be changed while the graph runs"
                )));
            }
            cfg.with_sets(&sets)?
        }
        _ => cfg.with_section("washout", text, "the preset")?,
    };
    let mut fresh = build(&next, platform)?;
    fresh.continue_from(washout);
    *washout = fresh;
    *cfg = next;
    Ok(())
}

/// `hexacue node washout`.
pub fn run(cfg: Config, args: &NodeArgs) -> anyhow::Result<()> {
    WashoutNode::new(cfg, args)
        .context("starting the washout process")?
        .run()
}
