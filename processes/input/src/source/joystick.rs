//! A Linux joystick (`/dev/input/jsN`, or `/dev/input/eventN` with
//! `input.joystick.format = "evdev"`) as driver input.
//!
//! The device is opened `O_NONBLOCK`; each poll reads what arrived (bounded),
//! reassembles whole `js_event`s and maps the configured axes and buttons to
//! steering, pedal torque and brake. A device that disappears — a read error
//! (`ENODEV` when unplugged), end of file (a FIFO whose writer closed), a
//! failed open — makes the source publish the safe neutral (steer 0, no
//! torque, brake `lost_brake`) flagged [`SourceFlags::DEVICE_LOST`], and it
//! re-opens the device every `reopen_interval_s`. After a (re)open the output
//! stays neutral ([`SourceFlags::NO_SIGNAL`]) until the first valid event
//! (the kernel sends the current state at once as `JS_EVENT_INIT` events).

use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Read};
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;

use hexacue_common::config::input::{DeviceFormat, JoystickConfig};
use hexacue_common::wire::DriverInput;

use super::axis::AxisMapping;
use super::evdev::EvdevReader;
use super::js_event::{JoystickState, JsEventReader};
use super::{OutputKind, Source, SourceCounters, SourceFlags, SourceFrame, SourceOutput};

/// Reads per poll at most (each up to [`READ_BUF_LEN`] bytes): a flood of
/// events cannot hold the frame up.
const MAX_READS_PER_POLL: usize = 16;
/// Read buffer, bytes (64 js_events, ≈ 21 evdev events).
const READ_BUF_LEN: usize = 512;

/// Steering, pedal and brake from a [`JoystickState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JoystickMapping {
    steer: AxisMapping,
    pedal: AxisMapping,
    brake: AxisMapping,
    brake_button: Option<u8>,
    steer_max_rad: f64,
    pedal_torque_max_nm: f64,
    lost_brake: f64,
}

impl JoystickMapping {
    /// From `[input.joystick]` (validated).
    pub fn new(c: &JoystickConfig) -> Self {
        JoystickMapping {
            steer: AxisMapping::new(&c.steer),
            pedal: AxisMapping::new(&c.pedal),
            brake: AxisMapping::new(&c.brake),
            brake_button: c.brake_button_number(),
            steer_max_rad: c.steer_max_deg.to_radians(),
            pedal_torque_max_nm: c.pedal_torque_max_nm,
            lost_brake: c.lost_brake,
        }
    }

    /// Pedal demand 0…1 (fraction of the rider's capacity) of `s`.
    pub fn pedal_demand(&self, s: &JoystickState) -> f64 {
        axis_value(&self.pedal, s).clamp(0.0, 1.0)
    }

    /// Driver input of `s`: steer = normalised steer axis × `steer_max_deg`
    /// (positive left); pedal torque = pedal demand × `pedal_torque_max_nm`;
    /// brake = the brake axis's positive part, or 1 with the brake button.
    /// Pedalling and braking at once: the brake wins (torque 0).
    pub fn driver_input(&self, s: &JoystickState) -> DriverInput {
        let mut brake = axis_value(&self.brake, s).clamp(0.0, 1.0);
        if let Some(b) = self.brake_button {
            if s.buttons[usize::from(b)] {
                brake = 1.0;
            }
        }
        let demand = if brake > 0.0 {
            0.0
        } else {
            self.pedal_demand(s)
        };
        DriverInput {
            steer_rad: axis_value(&self.steer, s) * self.steer_max_rad,
            pedal_torque_nm: demand * self.pedal_torque_max_nm,
            brake,
        }
    }

    /// The axis numbers of steer, pedal and brake (`None`: unmapped).
    pub fn axis_numbers(&self) -> [Option<u8>; 3] {
        [self.steer.axis, self.pedal.axis, self.brake.axis]
    }

    /// The brake button, if any.
    pub fn brake_button(&self) -> Option<u8> {
        self.brake_button
    }

    /// The safe neutral: straight, no torque, brake on.
    pub fn neutral(&self) -> DriverInput {
        DriverInput {
            steer_rad: 0.0,
            pedal_torque_nm: 0.0,
            brake: self.lost_brake,
        }
    }
}

/// The mapped value of an axis; 0 when unmapped or not yet reported.
fn axis_value(a: &AxisMapping, s: &JoystickState) -> f64 {
    match a.axis {
        Some(n) if s.axis_seen[usize::from(n)] => a.map(s.axes[usize::from(n)]),
        _ => 0.0,
    }
}

/// The event decoder of the device's interface.
#[derive(Debug, Clone)]
enum Reader {
    Js(JsEventReader),
    Evdev(EvdevReader),
}

impl Reader {
    fn reset(&mut self) {
        match self {
            Reader::Js(r) => r.reset(),
            Reader::Evdev(r) => r.reset(),
        }
    }

    fn feed(&mut self, b: &[u8], c: &mut SourceCounters, s: &mut JoystickState) -> usize {
        match self {
            Reader::Js(r) => r.feed(b, c, |e| s.apply(e)),
            Reader::Evdev(r) => r.feed(b, c, |e| e.apply(s)),
        }
    }
}

/// A joystick device as a [`Source`] of driver input.
#[derive(Debug)]
pub struct JoystickSource {
    path: PathBuf,
    file: Option<File>,
    reader: Reader,
    state: JoystickState,
    mapping: JoystickMapping,
    reopen_interval_ns: u64,
    next_open_ns: u64,
    opened_once: bool,
    seen_event: bool,
    counters: SourceCounters,
    buf: [u8; READ_BUF_LEN],
}

impl JoystickSource {
    /// A source for `[input.joystick]`; the device is opened on the first poll.
    pub fn new(c: &JoystickConfig) -> Self {
        JoystickSource {
            path: PathBuf::from(&c.device),
            file: None,
            reader: match c.format {
                DeviceFormat::Js => Reader::Js(JsEventReader::new()),
                DeviceFormat::Evdev => Reader::Evdev(EvdevReader::new()),
            },
            state: JoystickState::default(),
            mapping: JoystickMapping::new(c),
            reopen_interval_ns: (c.reopen_interval_s.max(0.0) * 1e9) as u64,
            next_open_ns: 0,
            opened_once: false,
            seen_event: false,
            counters: SourceCounters::default(),
            buf: [0; READ_BUF_LEN],
        }
    }

    /// The device's current state (raw axes and buttons), for a probe.
    pub fn state(&self) -> &JoystickState {
        &self.state
    }

    /// The mapping in use.
    pub fn mapping(&self) -> &JoystickMapping {
        &self.mapping
    }

    /// True while the device is open.
    pub fn is_open(&self) -> bool {
        self.file.is_some()
    }

    fn try_open(&mut self, now_ns: u64) {
        match OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&self.path)
        {
            Ok(f) => {
                self.file = Some(f);
                if self.opened_once {
                    self.counters.reopens += 1;
                }
                self.opened_once = true;
                self.reader.reset();
                self.state = JoystickState::default();
                self.seen_event = false;
            }
            Err(_) => {
                self.counters.open_failures += 1;
                self.next_open_ns = now_ns.saturating_add(self.reopen_interval_ns);
            }
        }
    }

    fn lose(&mut self, now_ns: u64) {
        self.file = None;
        self.counters.lost += 1;
        self.state = JoystickState::default();
        self.seen_event = false;
        self.next_open_ns = now_ns.saturating_add(self.reopen_interval_ns);
    }

    /// Read what arrived; `false` when the device is gone.
    fn read_available(&mut self) -> bool {
        let Some(file) = self.file.as_mut() else {
            return false;
        };
        for _ in 0..MAX_READS_PER_POLL {
            match file.read(&mut self.buf) {
                Ok(0) => return false,
                Ok(n) => {
                    let got = self
                        .reader
                        .feed(&self.buf[..n], &mut self.counters, &mut self.state);
                    self.seen_event |= got > 0;
                    if n < READ_BUF_LEN {
                        return true;
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => return true,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => {
                    self.counters.read_errors += 1;
                    return false;
                }
            }
        }
        true
    }
}

impl Source for JoystickSource {
    fn output_kind(&self) -> OutputKind {
        OutputKind::Driver
    }

    fn poll(&mut self, now_ns: u64) -> SourceFrame {
        if self.file.is_none() && now_ns >= self.next_open_ns {
            self.try_open(now_ns);
        }
        if self.file.is_some() && !self.read_available() {
            self.lose(now_ns);
        }
        let (input, flags) = if self.file.is_none() {
            (
                self.mapping.neutral(),
                SourceFlags::DEVICE_LOST | SourceFlags::NEUTRAL | SourceFlags::NO_SIGNAL,
            )
        } else if !self.seen_event {
            (
                self.mapping.neutral(),
                SourceFlags::NEUTRAL | SourceFlags::NO_SIGNAL,
            )
        } else {
            (self.mapping.driver_input(&self.state), 0)
        };
        SourceFrame {
            output: SourceOutput::Driver(input),
            flags: SourceFlags(flags),
            counters: self.counters,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::js_event::JsEvent;

    fn state_with(events: &[JsEvent]) -> JoystickState {
        let mut s = JoystickState::default();
        for e in events {
            s.apply(e);
        }
        s
    }

    #[test]
    fn default_mapping_one_stick_rides() {
        let c = JoystickConfig::default();
        let m = JoystickMapping::new(&c);
        // Stick left (negative X) steers left (positive); forward (negative Y) pedals.
        let d = m.driver_input(&state_with(&[
            JsEvent::axis(0, -32767),
            JsEvent::axis(1, -32767),
        ]));
        assert!((d.steer_rad - c.steer_max_deg.to_radians()).abs() < 1e-9);
        assert!((d.pedal_torque_nm - c.pedal_torque_max_nm).abs() < 1e-9);
        assert_eq!(d.brake, 0.0);
        // Back brakes, no torque.
        let d = m.driver_input(&state_with(&[JsEvent::axis(1, 32767)]));
        assert_eq!((d.pedal_torque_nm, d.brake), (0.0, 1.0));
        // Nothing reported: straight, no torque, no brake.
        assert_eq!(
            m.driver_input(&JoystickState::default()),
            DriverInput::default()
        );
    }

    #[test]
    fn brake_button_overrides_pedal() {
        let c = JoystickConfig {
            brake_button: 3,
            ..JoystickConfig::default()
        };
        let m = JoystickMapping::new(&c);
        let d = m.driver_input(&state_with(&[
            JsEvent::axis(1, -32767),
            JsEvent::button(3, true),
        ]));
        assert_eq!((d.pedal_torque_nm, d.brake), (0.0, 1.0));
    }

    #[test]
    fn missing_device_is_lost_and_retried() {
        let c = JoystickConfig {
            device: "/nonexistent/js0".into(),
            reopen_interval_s: 0.5,
            ..JoystickConfig::default()
        };
        let mut s = JoystickSource::new(&c);
        let f = s.poll(0);
        assert!(f.flags.has(SourceFlags::DEVICE_LOST | SourceFlags::NEUTRAL));
        assert_eq!(f.output, SourceOutput::Driver(s.mapping().neutral()));
        assert_eq!(f.counters.open_failures, 1);
        // Not retried before the interval, retried after it.
        assert_eq!(s.poll(400_000_000).counters.open_failures, 1);
        assert_eq!(s.poll(500_000_000).counters.open_failures, 2);
    }
}
