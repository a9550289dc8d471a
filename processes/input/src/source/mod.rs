//! Input sources: what the input reader publishes each 20 ms frame.
//!
//! A [`Source`] is polled once per frame with the frame's time and answers
//! with a [`SourceFrame`]: driver input (for the bicycle dynamics) or vehicle
//! motion (the game is the vehicle model), plus [`SourceFlags`] saying how
//! trustworthy the frame is and [`SourceCounters`] of everything rejected or
//! odd so far. `poll` never allocates, locks or formats.
//!
//! One file per source: [`ScenarioSource`] (a scenario in real time),
//! [`JoystickSource`] (a Linux `js_event` device), [`OutSimSource`] (OutSim
//! telemetry over UDP, through the [`TelemetryGuard`]); [`AnySource`] is the
//! one `input.source` selects. A new source implements [`Source`] and gets a
//! variant there.

pub mod any;
pub mod axis;
pub mod evdev;
pub mod joystick;
pub mod js_event;
pub mod outsim;
pub mod outsim_packet;
pub mod scenario;
pub mod telemetry_guard;

pub use any::{AnySource, SourceError};
pub use axis::AxisMapping;
pub use evdev::{EvdevReader, InputEvent, EV_ABS, EV_KEY, EV_SYN};
pub use joystick::{JoystickMapping, JoystickSource};
pub use js_event::{JsEvent, JsEventReader, JS_EVENT_AXIS, JS_EVENT_BUTTON, JS_EVENT_INIT};
pub use outsim::{OutSimError, OutSimSource};
pub use outsim_packet::{OutSimPacket, OUTSIM_LEN, OUTSIM_LEN_WITH_ID};
pub use scenario::{AtEnd, ScenarioSource};
pub use telemetry_guard::{GuardConfig, MotionSample, TelemetryGuard};

use hexacue_common::wire::{DriverInput, VehicleMotion};

/// What a source delivers for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SourceOutput {
    /// Driver input, for the bicycle dynamics.
    Driver(DriverInput),
    /// Vehicle motion, bypassing the dynamics.
    Motion(VehicleMotion),
}

/// Which kind of [`SourceOutput`] a source delivers (fixed per source).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// [`SourceOutput::Driver`].
    Driver,
    /// [`SourceOutput::Motion`].
    Motion,
}

/// Status bits of one frame (several may be set).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct SourceFlags(pub u32);

impl SourceFlags {
    /// Nothing valid has arrived since the source was (re)opened.
    pub const NO_SIGNAL: u32 = 1 << 0;
    /// The joystick device is gone (read error, EOF, open failure).
    pub const DEVICE_LOST: u32 = 1 << 1;
    /// The output is the safe neutral (no torque, brake on).
    pub const NEUTRAL: u32 = 1 << 2;
    /// Telemetry lost (timeout or nonsense): the motion decays to / is at rest.
    pub const STALE: u32 = 1 << 3;
    /// No fresh telemetry this frame: the last value is held (within the timeout).
    pub const HOLDING: u32 = 1 << 4;
    /// After a discontinuity: waiting for consistent packets.
    pub const RESYNC: u32 = 1 << 5;
    /// Blending from rest (or the held value) back to live telemetry.
    pub const BLENDING: u32 = 1 << 6;
    /// The output slew limit changed the output this frame.
    pub const RATE_LIMITED: u32 = 1 << 7;
    /// The scenario has ended (it holds its last frame).
    pub const ENDED: u32 = 1 << 8;

    /// Every flag with its lower-case name, in bit order.
    pub const NAMES: [(u32, &'static str); 9] = [
        (Self::NO_SIGNAL, "no-signal"),
        (Self::DEVICE_LOST, "device-lost"),
        (Self::NEUTRAL, "neutral"),
        (Self::STALE, "stale"),
        (Self::HOLDING, "holding"),
        (Self::RESYNC, "resync"),
        (Self::BLENDING, "blending"),
        (Self::RATE_LIMITED, "rate-limited"),
        (Self::ENDED, "ended"),
    ];

    /// True when every bit of `bits` is set.
    pub fn has(self, bits: u32) -> bool {
        self.0 & bits == bits
    }

    /// True when any bit of `bits` is set.
    pub fn any(self, bits: u32) -> bool {
        self.0 & bits != 0
    }
}

/// Why an input (datagram, event) was rejected: it never reaches the output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(usize)]
pub enum RejectReason {
    /// Shorter than the format's size.
    TooShort = 0,
    /// Longer than any size the format has.
    Oversized = 1,
    /// Between the allowed sizes, or not a whole number of records.
    WrongLength = 2,
    /// A format version or variant this reader does not implement (OutSim2's
    /// `LFST` header).
    WrongVersion = 3,
    /// The OutSim ID differs from `input.outsim.expected_id` (or is missing).
    WrongId = 4,
    /// A NaN or infinite value.
    NonFinite = 5,
    /// A value beyond physical sense (acceleration, rate, speed, angle).
    OutOfRange = 6,
    /// A datagram from an address not in `input.outsim.allowed_sources`.
    Sender = 7,
    /// A `js_event` type that is not one of button, axis (+ init), or an
    /// evdev type beyond `EV_MAX`.
    EventType = 8,
    /// A button `js_event` whose value is not 0 or 1 (evdev key: 0, 1, 2).
    ButtonValue = 9,
}

impl RejectReason {
    /// Number of reasons (length of [`SourceCounters::rejected`]).
    pub const COUNT: usize = 10;
    /// Every reason, in index order.
    pub const ALL: [RejectReason; Self::COUNT] = [
        Self::TooShort,
        Self::Oversized,
        Self::WrongLength,
        Self::WrongVersion,
        Self::WrongId,
        Self::NonFinite,
        Self::OutOfRange,
        Self::Sender,
        Self::EventType,
        Self::ButtonValue,
    ];

    /// Lower-case name, for summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::TooShort => "too-short",
            Self::Oversized => "oversized",
            Self::WrongLength => "wrong-length",
            Self::WrongVersion => "wrong-version",
            Self::WrongId => "wrong-id",
            Self::NonFinite => "non-finite",
            Self::OutOfRange => "out-of-range",
            Self::Sender => "sender",
            Self::EventType => "event-type",
            Self::ButtonValue => "button-value",
        }
    }
}

/// Game nonsense: well-formed telemetry that must not move the platform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(usize)]
pub enum Anomaly {
    /// The same motion content as the previous packet (paused, menu, frozen).
    Frozen = 0,
    /// Same time as the previous packet, different content.
    TimeStopped = 1,
    /// Time earlier than the previous packet's (replay rewind, restart).
    TimeBackwards = 2,
    /// Time later than the previous packet's by more than `max_gap_s`.
    TimeJump = 3,
    /// Every motion field zero (menus, some games between sessions).
    AllZero = 4,
    /// Position far from where the previous velocity puts it (reset to pits).
    Teleport = 5,
    /// Velocity changed faster than `velocity_jump_mps2` (reset).
    VelocityJump = 6,
    /// No fresh telemetry for longer than `timeout_s`.
    Timeout = 7,
}

impl Anomaly {
    /// Number of anomalies (length of [`SourceCounters::anomalies`]).
    pub const COUNT: usize = 8;
    /// Every anomaly, in index order.
    pub const ALL: [Anomaly; Self::COUNT] = [
        Self::Frozen,
        Self::TimeStopped,
        Self::TimeBackwards,
        Self::TimeJump,
        Self::AllZero,
        Self::Teleport,
        Self::VelocityJump,
        Self::Timeout,
    ];

    /// Lower-case name, for summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Frozen => "frozen",
            Self::TimeStopped => "time-stopped",
            Self::TimeBackwards => "time-backwards",
            Self::TimeJump => "time-jump",
            Self::AllZero => "all-zero",
            Self::Teleport => "teleport",
            Self::VelocityJump => "velocity-jump",
            Self::Timeout => "timeout",
        }
    }
}

/// Counters since the source was created (monotonic, never reset).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SourceCounters {
    /// Inputs (datagrams, events) accepted.
    pub accepted: u64,
    /// Inputs rejected, by [`RejectReason`] index.
    pub rejected: [u64; RejectReason::COUNT],
    /// Game nonsense seen, by [`Anomaly`] index.
    pub anomalies: [u64; Anomaly::COUNT],
    /// Times the device or the telemetry was lost.
    pub lost: u64,
    /// Successful re-opens of a lost device.
    pub reopens: u64,
    /// Failed open attempts.
    pub open_failures: u64,
    /// Socket or device read errors other than "would block".
    pub read_errors: u64,
}

impl SourceCounters {
    /// Rejections for `reason`.
    pub fn rejected(&self, reason: RejectReason) -> u64 {
        self.rejected[reason as usize]
    }

    /// Occurrences of `anomaly`.
    pub fn anomaly(&self, anomaly: Anomaly) -> u64 {
        self.anomalies[anomaly as usize]
    }

    /// All rejections.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }

    pub(crate) fn reject(&mut self, reason: RejectReason) {
        self.rejected[reason as usize] += 1;
    }

    pub(crate) fn note(&mut self, anomaly: Anomaly) {
        self.anomalies[anomaly as usize] += 1;
    }
}

/// One frame of a source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceFrame {
    /// What to publish.
    pub output: SourceOutput,
    /// How it came about.
    pub flags: SourceFlags,
    /// Counters so far.
    pub counters: SourceCounters,
}

/// A source of one frame per 20 ms.
pub trait Source {
    /// Which kind of output [`Source::poll`] gives.
    fn output_kind(&self) -> OutputKind;

    /// The frame due at `now_ns` (CLOCK_MONOTONIC, ns; non-decreasing between
    /// calls). Reads whatever arrived since the last call; never blocks,
    /// never allocates.
    fn poll(&mut self, now_ns: u64) -> SourceFrame;
}

/// Vehicle at rest on level ground: f = (0, 0, +g), no rotation.
pub fn rest_motion() -> VehicleMotion {
    VehicleMotion {
        specific_force_mps2: [0.0, 0.0, hexacue_common::constants::GRAVITY_MPS2],
        ..VehicleMotion::default()
    }
}
