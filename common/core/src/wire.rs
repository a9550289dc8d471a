//! Wire types: every message exchanged between hexacue processes.
//!
//! Each type is `#[repr(C)]`, fixed-size, `Copy`, and carries an explicit
//! versioned iceoryx2 type name; bump the suffix whenever the layout changes
//! so mismatched binaries fail to open the service instead of misreading it.
//! Per-sample metadata (sequence, timestamps) travels in [`FrameHeader`], the
//! iceoryx2 user header, not in the payloads. Each payload names its service
//! through [`Topic::SERVICE`]; the full service name is
//! `<graph prefix>/<SERVICE>`.

use iceoryx2::prelude::ZeroCopySend;

use crate::Pose;

/// A payload type bound to one service name.
pub trait Topic: Copy + Default + ZeroCopySend + core::fmt::Debug + 'static {
    /// Service name suffix (the graph prefix goes in front).
    const SERVICE: &'static str;

    /// This sample with every measurement NaN: what a process publishes
    /// while a fault injection poisons its output. Types without
    /// measurements return themselves.
    fn poisoned(&self) -> Self {
        *self
    }
}

/// User header carried by every sample.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::FrameHeader.v1")]
#[repr(C)]
pub struct FrameHeader {
    /// Frame sequence number, assigned by the input reader and propagated.
    pub seq: u64,
    /// When the input reader published this frame, CLOCK_MONOTONIC, ns
    /// (0: the sample carries no frame, e.g. a supervisor tick before the
    /// first pose command).
    pub origin_time_ns: u64,
    /// When this sample was published by its own stage, CLOCK_MONOTONIC, ns.
    pub publish_time_ns: u64,
}

/// Driver input: what the rider does with the joystick (or a scenario).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::DriverInput.v1")]
#[repr(C)]
pub struct DriverInput {
    /// Steering angle at the front wheel, rad, positive = steer left.
    pub steer_rad: f64,
    /// Pedalling torque at the rear wheel, N·m (≥ 0).
    pub pedal_torque_nm: f64,
    /// Brake demand, 0 (off) … 1 (full).
    pub brake: f64,
}

impl Topic for DriverInput {
    const SERVICE: &'static str = "driver_input";

    fn poisoned(&self) -> Self {
        DriverInput {
            steer_rad: f64::NAN,
            pedal_torque_nm: f64::NAN,
            brake: f64::NAN,
        }
    }
}

/// Vehicle motion at the rider's head, from the bicycle dynamics.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::VehicleMotion.v1")]
#[repr(C)]
pub struct VehicleMotion {
    /// Specific force f = a − g at the head, m/s², in the frame chosen by
    /// `dynamics.output_frame` ("road": heading and road pitch, no lean — the
    /// default; "body": the leaned bicycle frame). At rest (0, 0, +g).
    pub specific_force_mps2: [f64; 3],
    /// Angular velocity of the vehicle, rad/s, same frame as the specific force.
    pub angular_velocity_rad_s: [f64; 3],
    /// Vehicle position in the world frame, m.
    pub position_m: [f64; 3],
    /// Vehicle attitude [roll, pitch, yaw], rad.
    pub attitude_rad: [f64; 3],
    /// Forward speed, m/s.
    pub speed_mps: f64,
}

impl Topic for VehicleMotion {
    const SERVICE: &'static str = "vehicle_motion";

    fn poisoned(&self) -> Self {
        VehicleMotion {
            specific_force_mps2: [f64::NAN; 3],
            angular_velocity_rad_s: [f64::NAN; 3],
            ..*self
        }
    }
}

/// Platform pose command from the washout.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::PlatformCommand.v1")]
#[repr(C)]
pub struct PlatformCommand {
    /// Surge relative to neutral, m.
    pub x_m: f64,
    /// Sway relative to neutral, m.
    pub y_m: f64,
    /// Heave relative to neutral, m.
    pub z_m: f64,
    /// Roll, rad.
    pub roll_rad: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
    /// Yaw, rad.
    pub yaw_rad: f64,
}

impl Topic for PlatformCommand {
    const SERVICE: &'static str = "platform_command";

    fn poisoned(&self) -> Self {
        PlatformCommand {
            x_m: f64::NAN,
            y_m: f64::NAN,
            z_m: f64::NAN,
            roll_rad: f64::NAN,
            pitch_rad: f64::NAN,
            yaw_rad: f64::NAN,
        }
    }
}

impl From<Pose> for PlatformCommand {
    fn from(p: Pose) -> Self {
        PlatformCommand {
            x_m: p.x_m,
            y_m: p.y_m,
            z_m: p.z_m,
            roll_rad: p.roll_rad,
            pitch_rad: p.pitch_rad,
            yaw_rad: p.yaw_rad,
        }
    }
}

impl From<PlatformCommand> for Pose {
    fn from(c: PlatformCommand) -> Self {
        Pose {
            x_m: c.x_m,
            y_m: c.y_m,
            z_m: c.z_m,
            roll_rad: c.roll_rad,
            pitch_rad: c.pitch_rad,
            yaw_rad: c.yaw_rad,
        }
    }
}

/// Leg command from the kinematics/safety supervisor to the servo drives.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::LegCommand.v2")]
#[repr(C)]
pub struct LegCommand {
    /// Commanded leg lengths, joint to joint, m.
    pub leg_length_m: [f64; 6],
    /// Commanded leg velocities, m/s.
    pub leg_velocity_mps: [f64; 6],
    /// Supervisor state code (see the kinematics crate).
    pub supervisor_state: u32,
    /// Drive enable request: [`ENABLE_OFF`], [`ENABLE_ON`] or
    /// [`ENABLE_RESET`].
    pub enable: u32,
}

/// [`LegCommand::enable`]: switch the drives off ("switch on disabled").
pub const ENABLE_OFF: u32 = 0;
/// [`LegCommand::enable`]: operation enabled wanted; a drive in fault stays
/// in fault.
pub const ENABLE_ON: u32 = 1;
/// [`LegCommand::enable`]: reset the drives' faults (the CiA 402 fault-reset
/// edge), then enable them. The supervisor asks for it only when it has
/// decided that the fault is recoverable.
pub const ENABLE_RESET: u32 = 2;

/// The CiA 301 emergency code of a drive whose setpoints stopped arriving
/// (life guard / heartbeat error): it quick-stops and reports this code. The
/// one drive fault the supervisor may recover from by itself
/// (`graph.supervisor.recovery.drive_timeout`).
pub const DRIVE_FAULT_COMMAND_TIMEOUT: u16 = 0x8130;

impl Topic for LegCommand {
    const SERVICE: &'static str = "leg_command";

    fn poisoned(&self) -> Self {
        LegCommand {
            leg_length_m: [f64::NAN; 6],
            leg_velocity_mps: [f64::NAN; 6],
            ..*self
        }
    }
}

/// Feedback from the servo drives.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::ServoFeedback.v1")]
#[repr(C)]
pub struct ServoFeedback {
    /// Actual leg lengths, m.
    pub actual_leg_m: [f64; 6],
    /// Actual leg velocities, m/s.
    pub actual_velocity_mps: [f64; 6],
    /// q-axis current per motor, A.
    pub iq_a: [f64; 6],
    /// Following error (command − actual) per axis, m.
    pub following_error_m: [f64; 6],
    /// CiA 402 statusword per axis.
    pub statusword: [u16; 6],
    /// Fault reason code per axis (0 = none).
    pub fault_code: [u16; 6],
}

impl Topic for ServoFeedback {
    const SERVICE: &'static str = "servo_feedback";

    fn poisoned(&self) -> Self {
        ServoFeedback {
            actual_leg_m: [f64::NAN; 6],
            actual_velocity_mps: [f64::NAN; 6],
            iq_a: [f64::NAN; 6],
            following_error_m: [f64::NAN; 6],
            ..*self
        }
    }
}

/// What the graph remembers of the servo emulator across its restarts (the
/// graph's memory, a blackboard the launcher keeps): the platform's last
/// physical state. The legs do not move while the drives are down, so a
/// restarted emulator resumes from here instead of a made-up pose.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("hexacue::ServoMemory.v1")]
#[repr(C)]
pub struct ServoMemory {
    /// 1 once a servo process has stored its state.
    pub valid: u32,
    /// Reserved, keeps the layout 8-byte aligned.
    pub reserved: u32,
    /// Actual leg lengths, m.
    pub actual_leg_m: [f64; 6],
    /// When they were stored, CLOCK_MONOTONIC, ns.
    pub stored_ns: u64,
}

/// What the washout used in one frame: the fuzzy inputs, the parameters
/// in force and the felt specific force; published by the washout process
/// right after each pose command (same sequence number and origin time),
/// on a polled topic (no notification: nobody in the frame path waits on it).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::WashoutTuning.v1")]
#[repr(C)]
pub struct WashoutTuning {
    /// Normalised translational margins DL `[x, y, z]` (1 far, 0 at the limit).
    pub dl: [f64; 3],
    /// Normalised angular margins AL `[roll, pitch, yaw]`.
    pub al: [f64; 3],
    /// Low-frequency specific force LFSF `[x, y, z]`, m/s².
    pub lfsf_mps2: [f64; 3],
    /// Translational high-pass cutoff ω_HPFD `[x, y, z]`, rad/s.
    pub w_hpf_d_rad_s: [f64; 3],
    /// Tilt low-pass cutoff ω_LPFD `[x, y]`, rad/s.
    pub w_lpf_d_rad_s: [f64; 2],
    /// Rotational high-pass cutoff ω_HPFθ `[roll, pitch, yaw]`, rad/s.
    pub w_hpf_theta_rad_s: [f64; 3],
    /// Specific-force scale K `[x, y, z]`.
    pub k: [f64; 3],
    /// Tilt-rate limit in force, rad/s.
    pub tilt_rate_limit_rad_s: f64,
    /// Specific force the rider feels on the platform, platform frame, m/s².
    pub platform_specific_force_mps2: [f64; 3],
    /// Washout mode of this frame: 1 fixed, 2 fuzzy.
    pub mode: u32,
    /// 1 when the plausibility guard replaced this frame's vehicle motion.
    pub motion_rejected: u32,
    /// Live-parameter generation in force (0: the start-up config; +1 per
    /// accepted `hexacue ctl set` / preset load).
    pub params_generation: u64,
}

impl Topic for WashoutTuning {
    const SERVICE: &'static str = "washout_tuning";
}

/// Longest text carried by a live-parameter request or answer, bytes
/// (a whole `[washout]` section with 128 long rules fits).
pub const PARAM_TEXT_MAX: usize = 32 * 1024;

/// Service-name suffix of the washout's live-parameter service
/// (request-response: [`ParamRequest`] → [`ParamResponse`]).
pub const WASHOUT_PARAMS_SERVICE: &str = "washout/params";

/// What a [`ParamRequest`] asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ParamOp {
    /// Return the `[washout]` section in force, as TOML.
    Get = 1,
    /// Apply `key=value` lines (config `--set` syntax, keys under
    /// `washout.`) over the section in force, validate, swap at the next
    /// frame.
    Set = 2,
    /// Replace the whole section by the given `[washout]` TOML (a preset),
    /// validate, swap at the next frame.
    Replace = 3,
}

/// A request on the washout's live-parameter service.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::ParamRequest.v1")]
#[repr(C)]
pub struct ParamRequest {
    /// [`ParamOp`] code.
    pub op: u32,
    /// Bytes of `text` in use.
    pub len: u32,
    /// UTF-8: the `key=value` lines (Set) or the TOML (Replace).
    pub text: [u8; PARAM_TEXT_MAX],
}

impl Default for ParamRequest {
    fn default() -> Self {
        ParamRequest {
            op: 0,
            len: 0,
            text: [0; PARAM_TEXT_MAX],
        }
    }
}

/// The washout's answer to a [`ParamRequest`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::ParamResponse.v1")]
#[repr(C)]
pub struct ParamResponse {
    /// 1 accepted (the change is in force from the next frame), 0 refused.
    pub accepted: u32,
    /// Bytes of `text` in use.
    pub len: u32,
    /// Generation in force after the request.
    pub generation: u64,
    /// Sequence number of the last frame computed before the change; the
    /// change is in force from the next frame on.
    pub last_seq: u64,
    /// UTF-8: the `[washout]` section in force as TOML (accepted), or the
    /// error, worded as for the config file (refused).
    pub text: [u8; PARAM_TEXT_MAX],
}

impl Default for ParamResponse {
    fn default() -> Self {
        ParamResponse {
            accepted: 0,
            len: 0,
            generation: 0,
            last_seq: 0,
            text: [0; PARAM_TEXT_MAX],
        }
    }
}

/// An accepted live-parameter change, published by the washout process on
/// [`ParamChange::SERVICE`] (polled, history 1) so that recordings show it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::ParamChange.v1")]
#[repr(C)]
pub struct ParamChange {
    /// Generation now in force.
    pub generation: u64,
    /// Last frame computed with the previous parameters.
    pub last_seq: u64,
    /// [`ParamOp`] code of the request.
    pub op: u32,
    /// Bytes of `text` in use.
    pub len: u32,
    /// UTF-8: the request's text (the `key=value` lines, or the preset TOML).
    pub text: [u8; PARAM_TEXT_MAX],
}

impl Default for ParamChange {
    fn default() -> Self {
        ParamChange {
            generation: 0,
            last_seq: 0,
            op: 0,
            len: 0,
            text: [0; PARAM_TEXT_MAX],
        }
    }
}

impl Topic for ParamChange {
    const SERVICE: &'static str = "washout_params";
}

/// Longest text of a [`GraphEvent`], bytes.
pub const EVENT_TEXT_MAX: usize = 240;

/// What a [`GraphEvent`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum EventKind {
    /// Free text.
    Note = 1,
    /// A fault was injected on purpose (`hexacue run --inject`).
    Inject = 2,
    /// The launcher restarted a process.
    Restart = 3,
    /// A process exited.
    Exit = 4,
}

/// A rare event of the graph (a restart, an injected fault), published on
/// [`GraphEvent::SERVICE`] (polled) by whoever causes it; recordings show it
/// and `hexacue report` marks it on its timelines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::GraphEvent.v1")]
#[repr(C)]
pub struct GraphEvent {
    /// [`EventKind`] code.
    pub kind: u32,
    /// Bytes of `text` in use.
    pub len: u32,
    /// UTF-8 description, e.g. `restarted washout (pid 1234)`.
    pub text: [u8; EVENT_TEXT_MAX],
}

impl Default for GraphEvent {
    fn default() -> Self {
        GraphEvent {
            kind: 0,
            len: 0,
            text: [0; EVENT_TEXT_MAX],
        }
    }
}

impl Topic for GraphEvent {
    const SERVICE: &'static str = "events";
}

/// Copy `s` into `buf` (cut at a character boundary if too long); returns
/// the bytes used.
pub fn put_text(buf: &mut [u8], s: &str) -> u32 {
    let mut n = s.len().min(buf.len());
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    buf[..n].copy_from_slice(&s.as_bytes()[..n]);
    buf[n..].fill(0);
    n as u32
}

/// The text in the first `len` bytes of `buf` (invalid UTF-8 replaced).
pub fn get_text(buf: &[u8], len: u32) -> String {
    let n = (len as usize).min(buf.len());
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

impl GraphEvent {
    /// An event of `kind` with `text`.
    pub fn new(kind: EventKind, text: &str) -> GraphEvent {
        let mut e = GraphEvent {
            kind: kind.code(),
            ..GraphEvent::default()
        };
        e.len = put_text(&mut e.text, text);
        e
    }

    /// Its text.
    pub fn text(&self) -> String {
        get_text(&self.text, self.len)
    }
}

/// Number of rejection reasons in [`InputSourceState::rejected`] (the
/// input crate's `RejectReason`, in its index order).
pub const INPUT_REJECT_REASONS: usize = 10;
/// Number of anomalies in [`InputSourceState::anomalies`] (the input
/// crate's `Anomaly`, in its index order).
pub const INPUT_ANOMALIES: usize = 8;

/// What the input reader's source did in one frame: its flags and its
/// counters so far. Published by the input process on `input_source` once
/// per frame, after the frame's data sample and with the same `seq` (no
/// notification, history 1: a polled topic for monitors and the recorder).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::InputSourceState.v1")]
#[repr(C)]
pub struct InputSourceState {
    /// Which source: 1 scenario, 2 joystick, 3 outsim.
    pub source: u32,
    /// The frame's flags (`hexacue_input::source::SourceFlags` bits:
    /// no-signal 1, device-lost 2, neutral 4, stale 8, holding 16, resync
    /// 32, blending 64, rate-limited 128, ended 256).
    pub flags: u32,
    /// Inputs (events, datagrams) accepted so far.
    pub accepted: u64,
    /// Inputs rejected so far, by reason (too-short, oversized,
    /// wrong-length, wrong-version, wrong-id, non-finite, out-of-range,
    /// sender, event-type, button-value).
    pub rejected: [u64; INPUT_REJECT_REASONS],
    /// Game nonsense seen so far, by kind (frozen, time-stopped,
    /// time-backwards, time-jump, all-zero, teleport, velocity-jump,
    /// timeout).
    pub anomalies: [u64; INPUT_ANOMALIES],
    /// Times the device or the telemetry was lost.
    pub lost: u64,
    /// Successful re-opens of a lost device.
    pub reopens: u64,
    /// Failed open attempts.
    pub open_failures: u64,
    /// Read errors other than "would block".
    pub read_errors: u64,
}

impl Topic for InputSourceState {
    const SERVICE: &'static str = "input_source";
}

/// Periodic status of one process, published on `<prefix>/status/<name>`
/// (see [`status_service`]): every few frames, at once on a state change and
/// on every deadline miss.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("hexacue::ProcessStatus.v4")]
#[repr(C)]
pub struct ProcessStatus {
    /// Which stage this process runs ([`StageKind`] code).
    pub stage: u32,
    /// Process state ([`ProcessState`] code).
    pub state: u32,
    /// Safety-supervisor state ([`SupervisorState`] code; kinematics only,
    /// 0 elsewhere).
    pub supervisor_state: u32,
    /// Latched fault ([`SupervisorFault`] code; kinematics only; the servo:
    /// 1 while any axis reports a fault).
    pub fault: u32,
    /// The axis (1–6) whose drive fault the supervisor latched, 0 for none.
    pub fault_axis: u32,
    /// That drive's emergency code (e.g. 0x8130), 0 for none.
    pub fault_drive_code: u32,
    /// Kinematics: 1 while the operator wants the platform engaged.
    pub engage_requested: u32,
    /// Stalls seen: wake-ups later than `graph.stall_threshold_ms` after
    /// they were due (a frozen process, graph or host).
    pub stalls: u64,
    /// The longest stall, ns.
    pub longest_stall_ns: u64,
    /// Waits interrupted by a signal (and resumed).
    pub interrupted_waits: u64,
    /// Frames received from upstream (distinct sequence numbers).
    pub frames_in: u64,
    /// Frames published downstream.
    pub frames_out: u64,
    /// Deadline misses on the upstream link (period + grace without data,
    /// then once per further period).
    pub deadline_misses: u64,
    /// Deadline misses on the second link (kinematics: servo feedback).
    pub feedback_misses: u64,
    /// Upstream frames never seen (gaps in the sequence numbers).
    pub frames_lost: u64,
    /// Frames whose processing overran the period; for the input reader,
    /// wake-ups later than the overrun threshold.
    pub overruns: u64,
    /// `notify()` calls that reported a missed event-service deadline
    /// (counted, never propagated).
    pub late_notifies: u64,
    /// Supervisor frames in which the limit filter changed the command.
    pub interventions: u64,
    /// Inputs rejected: the supervisor's non-finite or out-of-range poses;
    /// the washout's implausible vehicle-motion frames.
    pub rejected: u64,
    /// Supervisor state transitions since start.
    pub transitions: u64,
    /// Kinematics: times the supervisor entered hold.
    pub holds: u64,
    /// Kinematics: frames spent in hold, all holds together.
    pub hold_frames: u64,
    /// Kinematics: the longest hold, frames.
    pub longest_hold_frames: u64,
    /// Kinematics: why the last hold began (1 frames missed, 2 poses
    /// rejected, 3 both; 0 no hold yet).
    pub hold_reason: u32,
    /// Padding (keeps the u64 fields aligned; always 0).
    pub reserved: u32,
    /// Kinematics: bad frames bridged without a hold (late or rejected,
    /// within `graph.hold_after_misses`).
    pub bridged_frames: u64,
    /// Latency of the last frame: this stage's publish time minus the
    /// frame's origin time, ns.
    pub last_latency_ns: u64,
    /// Largest such latency seen, ns.
    pub max_latency_ns: u64,
    /// The frame after which allocations are counted (the end of warm-up);
    /// 0 while the process is still warming up.
    pub counting_since_frame: u64,
    /// Heap allocations the frame thread made since warm-up (the counting
    /// allocator of the `hexacue` binary, per thread).
    pub allocations_after_warmup: u64,
    /// iceoryx2 sample loans since warm-up: iceoryx2 0.10 allocates one
    /// small block per loan (`ChunkMutSharedState::new`), so
    /// `allocations_after_warmup − loans_after_warmup` is what our own code
    /// allocated.
    pub loans_after_warmup: u64,
}

impl Topic for ProcessStatus {
    /// Prefix of the status topics; each process publishes on
    /// [`status_service`]`(name)`.
    const SERVICE: &'static str = "status";
}

/// Service-name suffix of a process's status topic: `status/<name>`.
pub fn status_service(process_name: &str) -> String {
    format!("status/{process_name}")
}

/// What a process of the graph is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum StageKind {
    /// The input reader (the 20 ms clock).
    Input = 1,
    /// Vehicle dynamics.
    Dynamics = 2,
    /// Washout.
    Washout = 3,
    /// Inverse kinematics + safety supervisor.
    Kinematics = 4,
    /// Servo-drive emulator.
    Servo = 5,
    /// The recorder (a consumer only, not in the frame path).
    Recorder = 6,
    /// The visual-system link: vehicle and platform pose datagrams over UDP
    /// (a consumer only, not in the frame path).
    Visual = 7,
}

/// Lifecycle state of a process (the `state` of [`ProcessStatus`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ProcessState {
    /// Setting up ports.
    Starting = 0,
    /// Ports are up; waiting for the first upstream frame.
    Ready = 1,
    /// Frames are flowing.
    Running = 2,
    /// Upstream missed its deadline (last status shows the misses).
    Starved = 3,
    /// Input reader: the ride ended; it holds the last input.
    Finished = 4,
    /// Shutting down.
    Stopping = 5,
}

/// States of the safety supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum SupervisorState {
    /// At the park pose, drives disabled.
    Parked = 1,
    /// Drives enabled, ramping from where the platform is to the live command.
    Engaging = 2,
    /// Following the live command within limits.
    Running = 3,
    /// Upstream missed a deadline: holding the last safe pose.
    Hold = 4,
    /// Ramping to the park pose within limits.
    Parking = 5,
    /// Drives disabled after a fault: until an explicit reset or, for a
    /// recoverable fault, until its cause is gone.
    Fault = 6,
    /// Drives disabled, the platform not at the park pose (after an e-stop
    /// and reset, a restarted supervisor mid-ride, a recovered fault without
    /// an engage request): until a park or an engage. "Parked" always means
    /// at the park pose and settled.
    Stopped = 7,
}

/// Why the supervisor latched a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum SupervisorFault {
    /// No fault.
    None = 0,
    /// Servo feedback stopped arriving while the drives were enabled.
    FeedbackLost = 1,
    /// A drive reported a fault that signals a physical problem.
    AxisFault = 2,
    /// A following error exceeded its limit.
    FollowingError = 3,
    /// Emergency stop requested on the control service.
    Estop = 4,
    /// The drives did not report "operation enabled" in time.
    EnableTimeout = 5,
    /// A drive quick-stopped because its setpoints stopped arriving
    /// ([`DRIVE_FAULT_COMMAND_TIMEOUT`]).
    DriveTimeout = 6,
}

/// Commands accepted on the control service.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ControlCommand {
    /// Enable the drives and ramp to the live command.
    Engage = 1,
    /// Ramp to the park pose and disable the drives.
    Park = 2,
    /// Disable the drives at once and latch a fault.
    Estop = 3,
    /// Clear a latched fault (parked when the platform is at the park pose,
    /// else stopped).
    Reset = 4,
    /// Only report the state.
    Status = 5,
}

macro_rules! wire_enum_codes {
    ($t:ty, $($v:ident = $name:literal),+ $(,)?) => {
        impl $t {
            /// The numeric code carried on the wire.
            pub fn code(self) -> u32 {
                self as u32
            }
            /// The value for a wire code, if it is one.
            pub fn from_code(code: u32) -> Option<Self> {
                $(if code == <$t>::$v as u32 { return Some(<$t>::$v); })+
                None
            }
            /// Lower-case name, as printed and as accepted on the command line.
            pub fn name(self) -> &'static str {
                match self { $(<$t>::$v => $name),+ }
            }
            /// Every value, in code order.
            pub const ALL: &'static [$t] = &[$(<$t>::$v),+];
        }
    };
}

wire_enum_codes!(
    StageKind,
    Input = "input",
    Dynamics = "dynamics",
    Washout = "washout",
    Kinematics = "kinematics",
    Servo = "servo",
    Recorder = "recorder",
    Visual = "visual"
);
wire_enum_codes!(
    ProcessState,
    Starting = "starting",
    Ready = "ready",
    Running = "running",
    Starved = "starved",
    Finished = "finished",
    Stopping = "stopping"
);
wire_enum_codes!(
    SupervisorState,
    Parked = "parked",
    Engaging = "engaging",
    Running = "running",
    Hold = "hold",
    Parking = "parking",
    Fault = "fault",
    Stopped = "stopped"
);
wire_enum_codes!(
    SupervisorFault,
    None = "none",
    FeedbackLost = "feedback-lost",
    AxisFault = "axis-fault",
    FollowingError = "following-error",
    Estop = "estop",
    EnableTimeout = "enable-timeout",
    DriveTimeout = "drive-timeout"
);
wire_enum_codes!(ParamOp, Get = "get", Set = "set", Replace = "replace");
wire_enum_codes!(
    EventKind,
    Note = "note",
    Inject = "inject",
    Restart = "restart",
    Exit = "exit"
);
wire_enum_codes!(
    ControlCommand,
    Engage = "engage",
    Park = "park",
    Estop = "estop",
    Reset = "reset",
    Status = "status"
);

/// Service-name suffix of the supervisor's control service
/// (request-response: [`ControlRequest`] → [`ControlResponse`]).
pub const CONTROL_SERVICE: &str = "control";

/// A request on the control service.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::ControlRequest.v1")]
#[repr(C)]
pub struct ControlRequest {
    /// [`ControlCommand`] code.
    pub command: u32,
    /// Reserved, keeps the layout 8-byte aligned.
    pub reserved: u32,
}

/// The supervisor's answer to a [`ControlRequest`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("hexacue::ControlResponse.v1")]
#[repr(C)]
pub struct ControlResponse {
    /// 1 when the command was accepted, 0 when refused in this state.
    pub accepted: u32,
    /// [`SupervisorState`] code after handling the command.
    pub state: u32,
    /// Latched [`SupervisorFault`] code.
    pub fault: u32,
    /// 1 when the operator wants the platform engaged.
    pub engage_requested: u32,
    /// Supervisor state transitions since start.
    pub transitions: u64,
    /// Limit interventions since start.
    pub interventions: u64,
    /// Rejected inputs since start.
    pub rejected: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enum_codes_round_trip() {
        for s in SupervisorState::ALL {
            assert_eq!(SupervisorState::from_code(s.code()), Some(*s));
        }
        for c in ControlCommand::ALL {
            assert_eq!(ControlCommand::from_code(c.code()), Some(*c));
        }
        assert_eq!(SupervisorState::from_code(0), None);
        assert_eq!(SupervisorFault::from_code(99), None);
        assert_eq!(StageKind::Servo.name(), "servo");
    }

    #[test]
    fn pose_and_platform_command_convert_both_ways() {
        let p = Pose {
            x_m: 0.1,
            y_m: -0.2,
            z_m: 0.03,
            roll_rad: 0.04,
            pitch_rad: -0.05,
            yaw_rad: 0.06,
        };
        let c = PlatformCommand::from(p);
        assert_eq!((c.x_m, c.y_m, c.z_m), (0.1, -0.2, 0.03));
        assert_eq!((c.roll_rad, c.pitch_rad, c.yaw_rad), (0.04, -0.05, 0.06));
        assert_eq!(Pose::from(c), p);
    }
}
