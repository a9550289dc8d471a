//! The Linux joystick event stream (`/dev/input/jsN`, `linux/joystick.h`).
//!
//! Each event is 8 bytes, little-endian on every Linux target this runs on:
//! `struct js_event { __u32 time; __s16 value; __u8 type; __u8 number; }`
//! (time in ms). `type` is [`JS_EVENT_BUTTON`] or [`JS_EVENT_AXIS`], or'ed
//! with [`JS_EVENT_INIT`] for the synthetic events the kernel sends on open
//! with the current state. [`JsEventReader`] takes bytes in any chunking
//! (a FIFO may split an event), keeps a partial event for the next call and
//! validates every whole one.

use super::{RejectReason, SourceCounters};

/// Button pressed/released.
pub const JS_EVENT_BUTTON: u8 = 0x01;
/// Axis moved.
pub const JS_EVENT_AXIS: u8 = 0x02;
/// Initial state of the device (or'ed with one of the above).
pub const JS_EVENT_INIT: u8 = 0x80;

/// Size of one event, bytes.
pub const JS_EVENT_LEN: usize = 8;

/// One joystick event.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct JsEvent {
    /// Event timestamp, ms (device clock, wraps).
    pub time_ms: u32,
    /// Axis position (−32767…32767) or button state (0/1).
    pub value: i16,
    /// Type bits.
    pub kind: u8,
    /// Axis or button number.
    pub number: u8,
}

impl JsEvent {
    /// Decode 8 bytes (no validation).
    pub fn from_bytes(b: [u8; JS_EVENT_LEN]) -> JsEvent {
        JsEvent {
            time_ms: u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            value: i16::from_le_bytes([b[4], b[5]]),
            kind: b[6],
            number: b[7],
        }
    }

    /// Encode to 8 bytes (tests, simulators).
    pub fn to_bytes(self) -> [u8; JS_EVENT_LEN] {
        let t = self.time_ms.to_le_bytes();
        let v = self.value.to_le_bytes();
        [t[0], t[1], t[2], t[3], v[0], v[1], self.kind, self.number]
    }

    /// An axis event.
    pub fn axis(number: u8, value: i16) -> JsEvent {
        JsEvent {
            time_ms: 0,
            value,
            kind: JS_EVENT_AXIS,
            number,
        }
    }

    /// A button event.
    pub fn button(number: u8, pressed: bool) -> JsEvent {
        JsEvent {
            time_ms: 0,
            value: i16::from(pressed),
            kind: JS_EVENT_BUTTON,
            number,
        }
    }

    /// Check the type bits and a button's value.
    pub fn validate(&self) -> Result<(), RejectReason> {
        match self.kind & !JS_EVENT_INIT {
            JS_EVENT_AXIS => Ok(()),
            JS_EVENT_BUTTON if matches!(self.value, 0 | 1) => Ok(()),
            JS_EVENT_BUTTON => Err(RejectReason::ButtonValue),
            _ => Err(RejectReason::EventType),
        }
    }

    /// True for an axis event (after [`JsEvent::validate`]).
    pub fn is_axis(&self) -> bool {
        self.kind & !JS_EVENT_INIT == JS_EVENT_AXIS
    }
}

/// Current state of every axis and button, as the events left it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JoystickState {
    /// Raw axis values by number (js_event values are i16; evdev's i32).
    pub axes: [i32; 256],
    /// Which axes have been reported since the last reset.
    pub axis_seen: [bool; 256],
    /// Button states by number.
    pub buttons: [bool; 256],
}

impl Default for JoystickState {
    fn default() -> Self {
        JoystickState {
            axes: [0; 256],
            axis_seen: [false; 256],
            buttons: [false; 256],
        }
    }
}

impl JoystickState {
    /// Apply one valid event.
    pub fn apply(&mut self, e: &JsEvent) {
        let n = usize::from(e.number);
        if e.is_axis() {
            self.axes[n] = i32::from(e.value);
            self.axis_seen[n] = true;
        } else {
            self.buttons[n] = e.value != 0;
        }
    }
}

/// Reassembles and validates `js_event`s from a byte stream.
#[derive(Debug, Clone, Default)]
pub struct JsEventReader {
    partial: [u8; JS_EVENT_LEN],
    have: usize,
}

impl JsEventReader {
    /// A reader with no partial event.
    pub fn new() -> Self {
        Self::default()
    }

    /// Drop a partial event (after the device was re-opened).
    pub fn reset(&mut self) {
        self.have = 0;
    }

    /// Bytes of a partial event kept for the next [`JsEventReader::feed`].
    pub fn pending(&self) -> usize {
        self.have
    }

    /// Feed bytes; every whole valid event goes to `on_event`, every invalid
    /// one is counted in `counters` and dropped. Returns the number of valid
    /// events.
    pub fn feed(
        &mut self,
        mut bytes: &[u8],
        counters: &mut SourceCounters,
        mut on_event: impl FnMut(&JsEvent),
    ) -> usize {
        let mut n = 0;
        while !bytes.is_empty() {
            let take = (JS_EVENT_LEN - self.have).min(bytes.len());
            self.partial[self.have..self.have + take].copy_from_slice(&bytes[..take]);
            self.have += take;
            bytes = &bytes[take..];
            if self.have < JS_EVENT_LEN {
                break;
            }
            self.have = 0;
            let e = JsEvent::from_bytes(self.partial);
            match e.validate() {
                Ok(()) => {
                    counters.accepted += 1;
                    n += 1;
                    on_event(&e);
                }
                Err(r) => counters.reject(r),
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn round_trip_and_layout() {
        let e = JsEvent {
            time_ms: 0x0403_0201,
            value: -2,
            kind: JS_EVENT_AXIS | JS_EVENT_INIT,
            number: 7,
        };
        let b = e.to_bytes();
        assert_eq!(b, [1, 2, 3, 4, 0xfe, 0xff, 0x82, 7]);
        assert_eq!(JsEvent::from_bytes(b), e);
        assert!(e.validate().is_ok() && e.is_axis());
    }

    #[test]
    fn split_events_are_reassembled() {
        let mut bytes = Vec::new();
        for i in 0..5u8 {
            bytes.extend_from_slice(&JsEvent::axis(i, i16::from(i) * 100).to_bytes());
        }
        let mut r = JsEventReader::new();
        let mut c = SourceCounters::default();
        let mut seen = Vec::new();
        for chunk in bytes.chunks(3) {
            r.feed(chunk, &mut c, |e| seen.push(*e));
        }
        assert_eq!(seen.len(), 5);
        assert_eq!(seen[4], JsEvent::axis(4, 400));
        assert_eq!(r.pending(), 0);
        assert_eq!(c.accepted, 5);
    }

    #[test]
    fn invalid_events_are_counted_not_applied() {
        let mut r = JsEventReader::new();
        let mut c = SourceCounters::default();
        let mut bad_type = JsEvent::axis(0, 5);
        bad_type.kind = 0x04;
        let mut both = JsEvent::axis(0, 5);
        both.kind = JS_EVENT_AXIS | JS_EVENT_BUTTON;
        let mut button = JsEvent::button(0, true);
        button.value = 2;
        let mut n = 0;
        for e in [bad_type, both, button] {
            n += r.feed(&e.to_bytes(), &mut c, |_| {
                panic!("applied an invalid event")
            });
        }
        assert_eq!(n, 0);
        assert_eq!(c.rejected(RejectReason::EventType), 2);
        assert_eq!(c.rejected(RejectReason::ButtonValue), 1);
        assert_eq!(c.accepted, 0);
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(
            chunks in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..40), 0..20)
        ) {
            let mut r = JsEventReader::new();
            let mut c = SourceCounters::default();
            let mut state = JoystickState::default();
            let mut total = 0usize;
            for ch in &chunks {
                total += ch.len();
                r.feed(ch, &mut c, |e| state.apply(e));
            }
            prop_assert_eq!(r.pending(), total % JS_EVENT_LEN);
            prop_assert_eq!(c.accepted + c.rejected_total(), (total / JS_EVENT_LEN) as u64);
        }
    }
}
