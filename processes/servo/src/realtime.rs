//! [`WallClockDrives`]: the drives run in wall-clock time, as the servo
//! process runs them, in a plain type (no ports, no clock of its own: the
//! caller passes the times), so tests can play any timing at it.
//!
//! Every wake-up advances the physics by exactly the time elapsed since
//! the previous one (62.5 µs substeps, the remainder carried). Between two
//! commands one extra wake-up catches the physics up ([`PRE_ADVANCE_NS`])
//! to just short of when the next command can first exist
//! ([`LOOKAHEAD_MARGIN_NS`]), so the command's own wake-up has little
//! physics left to compute.
//!
//! **Setpoints on the frame grid** ([`SetpointTiming::Grid`], experimental;
//! the servo process uses [`SetpointTiming::Arrival`]). A CSP drive on a field bus takes its
//! setpoints on a fixed cycle (the SYNC0 event of EtherCAT distributed
//! clocks, ETG.1020), so the master's jitter never reaches the
//! interpolation. The emulator does the same with the input's frame grid
//! ([`FrameGrid`]): the setpoint of the frame whose grid instant is `g` is
//! reached at `g + T + PLAYOUT_DELAY` (`T` = 20 ms), however late it
//! arrived; a hold tick's setpoint (the supervisor's, with no new frame) is
//! reached one period after the previous one; none further ahead than an
//! on-time frame's. Each new setpoint starts a
//! straight segment from where the demand is to that point in time. A
//! setpoint that arrives after the previous segment ended finds the demand
//! extrapolating at the last segment's velocity (the drive's setpoint
//! extrapolation, [`crate::demand`]), so for smooth motion the new segment
//! has the velocity the old one had. A setpoint whose own instant has
//! passed is extrapolated forward with the command's leg velocity to the
//! end of a half-frame segment, for up to one frame; later still it is
//! taken as it stands, over one frame.

use hexacue_common::constants::FRAME_PERIOD_NS;
use hexacue_common::wire::{FrameHeader, LegCommand, ENABLE_OFF};
use hexacue_runtime::ports::Frame;

use crate::grid::FrameGrid;
use crate::ServoDrives;

/// Longest physics step taken at once after a stall, s.
pub const MAX_ADVANCE_S: f64 = 0.5;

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
/// physics that far ahead of the wall clock and leave the command's
/// wake-up this margin plus the input's lateness and the chain's latency.
pub const LOOKAHEAD_MARGIN_NS: u64 = 50_000;

/// How long after its frame's grid instant a setpoint's segment may start
/// without the demand extrapolating first, ns: above the chain's latency
/// from the input to the servo on an unloaded host (p99.9 ≈ 0.2 ms), so an
/// on-time command always starts its segment before the previous one ends.
pub const PLAYOUT_DELAY_NS: u64 = 500_000;

/// Shortest segment a late setpoint is given, ns (half a frame).
const MIN_SEGMENT_NS: u64 = FRAME_PERIOD_NS / 2;

/// When a setpoint's segment ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SetpointTiming {
    /// One frame after the setpoint arrived, whenever that was: a drive
    /// without a sync cycle (what the servo process does). Late and
    /// bunched setpoints change the demand's velocity by the jitter.
    #[default]
    Arrival,
    /// On the frame grid (the module overview). Experimental: measured
    /// against [`SetpointTiming::Arrival`] in the servo's `late_frames`
    /// tests, not yet better under load (docs/faults.md).
    Grid,
}

/// The drives, their physics time and the frame grid of their commands.
#[derive(Debug, Clone)]
pub struct WallClockDrives {
    drives: ServoDrives,
    timing: SetpointTiming,
    /// Time the physics has reached, ns (may be ahead of the wall clock
    /// after a catch-up).
    physics_ns: u64,
    pre_advanced: bool,
    grid: FrameGrid,
    /// When the demand reaches the last setpoint, ns (0: none yet).
    knot_ns: u64,
    /// Header of the last command taken.
    last_header: FrameHeader,
}

impl WallClockDrives {
    /// The drives with their physics at `now_ns`.
    pub fn new(drives: ServoDrives, now_ns: u64) -> Self {
        WallClockDrives {
            drives,
            timing: SetpointTiming::Arrival,
            physics_ns: now_ns,
            pre_advanced: false,
            grid: FrameGrid::new(),
            knot_ns: 0,
            last_header: FrameHeader::default(),
        }
    }

    /// The same with setpoints timed by `timing`.
    pub fn with_timing(mut self, timing: SetpointTiming) -> Self {
        self.timing = timing;
        self
    }

    /// The drives.
    pub fn drives(&self) -> &ServoDrives {
        &self.drives
    }

    /// The drives, to change (fault injection, tests).
    pub fn drives_mut(&mut self) -> &mut ServoDrives {
        &mut self.drives
    }

    /// Time the physics has reached, ns.
    pub fn physics_ns(&self) -> u64 {
        self.physics_ns
    }

    /// When the catch-up between two commands is due (`None`: done since
    /// the last command).
    pub fn catch_up_at_ns(&self) -> Option<u64> {
        (!self.pre_advanced).then_some(self.physics_ns + PRE_ADVANCE_NS)
    }

    /// The catch-up wake-up at `now_ns`: the physics runs with the setpoint
    /// in force up to just short of the next command's earliest origin,
    /// never more than a frame ahead of `now_ns`. `last_origin_ns` is the
    /// last fresh command's origin (a guess of the grid before there is
    /// one).
    pub fn catch_up(&mut self, now_ns: u64, last_origin_ns: u64) {
        let next_origin = self
            .grid
            .next_ns()
            .unwrap_or(last_origin_ns + FRAME_PERIOD_NS);
        let until = now_ns
            .max(next_origin.saturating_sub(LOOKAHEAD_MARGIN_NS))
            .min(now_ns + FRAME_PERIOD_NS);
        self.advance_to(until);
        self.pre_advanced = true;
    }

    /// A wake-up at `woke_ns`, with the newest leg command if one came: the
    /// physics up to then with the setpoint in force, then the command's
    /// enable request and setpoint. The command must have finite lengths.
    pub fn wake(&mut self, woke_ns: u64, cmd: Option<&Frame<LegCommand>>) {
        // The physics may be ahead of the wall clock after a catch-up: then
        // nothing is left to advance, and its time stays where it is.
        self.advance_to(woke_ns);
        let Some(c) = cmd.filter(|c| c.header != self.last_header) else {
            // None, or the same sample again (a duplicate): nothing new.
            return;
        };
        self.last_header = c.header;
        if c.fresh {
            self.grid.observe(c.header.origin_time_ns);
            self.pre_advanced = false;
        }
        self.drives.follow_enable(c.value.enable);
        if c.value.enable != ENABLE_OFF && self.timing == SetpointTiming::Arrival {
            self.drives.set_setpoint(&c.value.leg_length_m);
        } else if c.value.enable != ENABLE_OFF {
            let knot = if c.fresh {
                self.grid.last_instant_ns().unwrap_or(self.physics_ns)
                    + FRAME_PERIOD_NS
                    + PLAYOUT_DELAY_NS
            } else {
                // A tick of the supervisor's with no new frame (hold, park):
                // the step of the slot after the last.
                self.knot_ns + FRAME_PERIOD_NS
            };
            // Never further ahead than an on-time frame's.
            let knot = knot.min(self.physics_ns + FRAME_PERIOD_NS + PLAYOUT_DELAY_NS);
            self.set_setpoint_at(&c.value, knot);
        }
    }

    /// The setpoint of `cmd`, to be reached at `knot_ns` (see the module
    /// overview for a knot that has passed).
    fn set_setpoint_at(&mut self, cmd: &LegCommand, knot_ns: u64) {
        let now = self.physics_ns;
        let (knot, ahead_s) = if knot_ns >= now + MIN_SEGMENT_NS {
            (knot_ns, 0.0)
        } else if knot_ns + FRAME_PERIOD_NS >= now + MIN_SEGMENT_NS {
            // Late: extrapolate it to the end of a half-frame segment.
            let knot = now + MIN_SEGMENT_NS;
            (knot, (knot - knot_ns) as f64 * 1e-9)
        } else {
            // Too late to extrapolate: as it stands, over one frame.
            (now + FRAME_PERIOD_NS, 0.0)
        };
        let mut legs = cmd.leg_length_m;
        if ahead_s > 0.0 {
            for (l, v) in legs.iter_mut().zip(&cmd.leg_velocity_mps) {
                if v.is_finite() {
                    *l += v * ahead_s;
                }
            }
        }
        self.knot_ns = knot;
        self.drives
            .set_setpoint_over(&legs, (knot - now) as f64 * 1e-9);
    }

    fn advance_to(&mut self, until_ns: u64) {
        let elapsed_s = (until_ns.saturating_sub(self.physics_ns) as f64 * 1e-9).min(MAX_ADVANCE_S);
        self.physics_ns = self.physics_ns.max(until_ns);
        self.drives.advance(elapsed_s);
    }
}
