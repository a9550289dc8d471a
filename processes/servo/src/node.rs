//! The servo-emulator process (`hexacue node servo`).
//!
//! The physics runs in wall-clock time: every wake-up advances the drives by
//! exactly the time elapsed since the previous one (62.5 µs substeps, the
//! remainder carried), then publishes the feedback; between two commands
//! one extra wake-up catches the physics up ([`PRE_ADVANCE_NS`]) to just
//! short of when the next command can first exist
//! ([`LOOKAHEAD_MARGIN_NS`]), so the command's own wake-up has only a few
//! tenths of a millisecond of physics left to compute. It wakes on each leg
//! command and otherwise at least once per frame, so it keeps running when
//! commands stop — the drives' own command watchdog then quick-stops them.
//! The platform starts where a previous servo of the graph left it (the
//! graph's memory, which the launcher keeps from the feedback, after a
//! restart) or resting at the supervisor's park pose, drives disabled,
//! brakes closed. The drives follow the leg command's enable
//! request (`ServoDrives::follow_enable`: on, reset-and-on, off).

use anyhow::Context;
use hexacue_common::config::Config;
use hexacue_common::constants::{FRAME_PERIOD_NS, FRAME_PERIOD_S};
use hexacue_common::wire::{
    FrameHeader, LegCommand, ProcessState, ServoFeedback, StageKind, Topic, ENABLE_OFF,
};
use hexacue_kinematics::StewartPlatform;
use hexacue_runtime::deadline::LinkDeadline;
use hexacue_runtime::memory::read_servo;
use hexacue_runtime::ports::{FramePublisher, FrameSubscriber, Woken};
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::stage::FrameStats;
use hexacue_runtime::time::monotonic_ns;
use hexacue_runtime::RuntimeError;

use crate::grid::FrameGrid;
use crate::{controlword, ServoDrives};

/// Options of `hexacue node servo`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NodeArgs {
    /// Options every process takes.
    #[command(flatten)]
    pub process: ProcessArgs,
}

/// Longest physics step taken at once after a stall, s.
const MAX_ADVANCE_S: f64 = 0.5;

/// While frames flow, the drives' physics is caught up once between two
/// commands, this long after the previous step (the socket timeout rounds
/// up to the kernel tick, 4 ms here, so the wake-up comes 12–16 ms after
/// the last command, before the next is due): the physics is causal, so
/// advancing the drives with the setpoint in force then is exactly what the
/// next command's wake-up would compute first, and that wake-up, the
/// critical path of the frame, is left with only the few ms since.
pub const PRE_ADVANCE_NS: u64 = 12_000_000;

/// How far short of the next command's earliest origin the catch-up stops.
/// The input publishes on an absolute 20 ms grid, late by its clock's
/// lateness (≥ 0), so no command's origin comes before its grid instant;
/// [`FrameGrid`] estimates the grid from the origins, within the smallest
/// lateness of the last 16 frames (a few µs here). Up to the next instant
/// the setpoint in force is the present one, so the catch-up can run the
/// physics that far ahead of the wall clock — it is what the next command's
/// wake-up would compute first — and leave that wake-up, the critical path,
/// this margin plus the input's lateness and the chain's latency of physics
/// (≈ 0.1 ms: 2 substeps). The margin covers the estimate's error; should a
/// command come earlier still, its setpoint takes effect at the physics'
/// time instead, that much late, once.
pub const LOOKAHEAD_MARGIN_NS: u64 = 50_000;

/// The servo-emulator process: the drives and their ports.
#[derive(Debug)]
pub struct ServoNode {
    started: Started,
    drives: ServoDrives,
    sub: FrameSubscriber<LegCommand>,
    publ: FramePublisher<ServoFeedback>,
    rejected: u64,
    link: LinkDeadline,
    stats: FrameStats,
    last: FrameHeader,
    last_step: u64,
    pre_advanced: bool,
    grid: FrameGrid,
}

impl ServoNode {
    /// Power the drives up at the park pose (disabled), join the graph and
    /// open the ports (the process is then `ready`).
    pub fn new(cfg: Config, args: &NodeArgs) -> anyhow::Result<Self> {
        let rig = StewartPlatform::new(&cfg.kinematics)
            .context("building the platform from [kinematics]")?;
        let mut drives = ServoDrives::new(&cfg.servo, rig.clone(), FRAME_PERIOD_S)?;
        let mut started = start(cfg, &args.process, StageKind::Servo)?;
        // Where the platform stands: what a previous servo of this graph
        // stored (a restart: the legs did not move while it was down), else
        // the park pose.
        let remembered = read_servo(&started.graph)?
            .filter(|m| m.valid == 1 && m.actual_leg_m.iter().all(|l| l.is_finite()));
        let legs = match remembered {
            Some(m) => {
                tracing::warn!(legs_m = ?m.actual_leg_m, "resuming from the platform's last state");
                m.actual_leg_m
            }
            None => rig.inverse(&started.cfg.graph.supervisor.park_pose.pose()),
        };
        match drives.power_up(&legs) {
            Ok(()) => drives.set_controlword_all(controlword::DISABLE_VOLTAGE),
            Err(e) => {
                tracing::warn!(error = %e, "cannot start where the platform stands; starting at neutral, disabled");
                drives = ServoDrives::new(&started.cfg.servo, rig, FRAME_PERIOD_S)?;
            }
        }
        let deadline_ns = started.cfg.graph.deadline_ns();
        let mut sub = FrameSubscriber::create(&started.graph, deadline_ns)?;
        sub.set_stall_threshold_ns(started.cfg.graph.stall_threshold_ns());
        let publ = FramePublisher::create(&started.graph, deadline_ns)?;
        started.ready()?;
        Ok(ServoNode {
            started,
            drives,
            sub,
            publ,
            rejected: 0,
            link: LinkDeadline::new(deadline_ns, FRAME_PERIOD_NS),
            stats: FrameStats::default(),
            last: FrameHeader::default(),
            last_step: monotonic_ns(),
            pre_advanced: false,
            grid: FrameGrid::new(),
        })
    }

    /// One wake-up of the loop.
    pub fn frame(&mut self) -> Result<(), RuntimeError> {
        let now = monotonic_ns();
        let timeout = self
            .link
            .timeout_ns(now)
            .unwrap_or(FRAME_PERIOD_NS)
            .min(FRAME_PERIOD_NS);
        // Catch the physics up between two commands ([`PRE_ADVANCE_NS`]).
        let pre_at = self.last_step + PRE_ADVANCE_NS;
        let early =
            if self.link.is_up() && !self.pre_advanced && pre_at > now && pre_at - now < timeout {
                Some(self.sub.wait(Some(pre_at - now))?)
            } else {
                None
            };
        match early {
            Some(Woken::Timeout) => {
                let t = monotonic_ns();
                // Up to the next command's earliest origin, never more than a
                // frame ahead of the wall clock ([`LOOKAHEAD_MARGIN_NS`]).
                let next_origin = self
                    .grid
                    .next_ns()
                    .unwrap_or(self.last.origin_time_ns + FRAME_PERIOD_NS);
                let until = t
                    .max(next_origin.saturating_sub(LOOKAHEAD_MARGIN_NS))
                    .min(t + FRAME_PERIOD_NS);
                let elapsed_s =
                    (until.saturating_sub(self.last_step) as f64 * 1e-9).min(MAX_ADVANCE_S);
                self.last_step = until;
                self.drives.advance(elapsed_s);
                self.pre_advanced = true;
                return Ok(());
            }
            Some(Woken::Notified) => {}
            None => {
                self.sub.wait(Some(timeout))?;
            }
        }
        let woke = monotonic_ns();
        // A leg command with a non-finite value is no command (counted as
        // rejected): the drives' watchdog sees the gap.
        let cmd = self.sub.take_latest()?.filter(|c| {
            let ok = c.value.leg_length_m.iter().all(|l| l.is_finite());
            if !ok {
                self.rejected += 1;
            }
            ok
        });
        // Physics up to now with the previous setpoint, then the new one.
        // The physics may be ahead of the wall clock after a catch-up: then
        // nothing is left to advance, and its time stays where it is.
        let elapsed_s = (woke.saturating_sub(self.last_step) as f64 * 1e-9).min(MAX_ADVANCE_S);
        self.last_step = self.last_step.max(woke);
        self.drives.advance(elapsed_s);
        if let Some(c) = &cmd {
            self.drives.follow_enable(c.value.enable);
            if c.value.enable != ENABLE_OFF {
                self.drives.set_setpoint(&c.value.leg_length_m);
            }
            if c.fresh {
                self.link.arrived(woke);
                self.last = c.header;
                self.grid.observe(c.header.origin_time_ns);
                self.pre_advanced = false;
            }
        }
        let feedback = self.drives.feedback();
        let sent = if self.started.poisoned() {
            feedback.poisoned()
        } else {
            feedback
        };
        let published = self
            .publ
            .publish(self.last.seq, self.last.origin_time_ns, sent)?;
        if let Some(c) = cmd.as_ref().filter(|c| c.fresh) {
            self.stats
                .published(&mut self.started, self.last.origin_time_ns, woke, published);
            self.started.status.frame_timing(
                c.header.seq,
                woke.saturating_sub(c.header.publish_time_ns),
                published.saturating_sub(woke),
                published,
            );
            self.started.status.set_state(ProcessState::Running);
        }
        if self.link.poll(monotonic_ns()) > 0 {
            self.started.status.set_state(ProcessState::Starved);
        }
        let s = self.started.status.status_mut();
        s.frames_in = self.sub.received();
        s.frames_lost = self.sub.lost();
        s.deadline_misses = self.link.misses();
        s.late_notifies = self.publ.late_notifies();
        s.frames_out = self.publ.sent();
        s.fault = u32::from(feedback.fault_code.iter().any(|&c| c != 0));
        s.rejected = self.rejected;
        self.started.status.set_wait_stats(self.sub.wait_stats());
        self.started.status.frame_done()
    }

    /// Samples this process has loaned and sent so far (its data topic and
    /// its status topic); iceoryx2 makes one allocation per loan.
    pub fn samples_sent(&self) -> u64 {
        self.publ.sent() + self.started.status.published()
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

/// `hexacue node servo`.
pub fn run(cfg: Config, args: &NodeArgs) -> anyhow::Result<()> {
    ServoNode::new(cfg, args)?.run()
}
