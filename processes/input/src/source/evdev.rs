//! The Linux evdev event stream (`/dev/input/eventN`, `linux/input.h`), as
//! an alternative to the joystick interface (`input.joystick.format =
//! "evdev"`).
//!
//! Each event is 24 bytes on 64-bit Linux, little-endian:
//! `struct input_event { struct timeval time (i64 s, i64 µs); __u16 type;
//! __u16 code; __s32 value; }`. `EV_ABS` events set axis `code` (0–255; the
//! `ABS_*` codes: X 0, Y 1, Z 2, RX 3, …); `EV_KEY` events with codes
//! 0x100–0x1ff set button `code − 0x100` (BTN_TRIGGER 0x120 → 32,
//! BTN_SOUTH 0x130 → 48); value 0 released, 1 pressed, 2 autorepeat. Other
//! known types (`EV_SYN`, `EV_MSC`, …) are accepted and ignored. Unlike
//! joydev, evdev sends no initial state on open: an axis counts as 0 until
//! it first moves.

use super::js_event::JoystickState;
use super::{RejectReason, SourceCounters};

/// Synchronisation (frame boundary).
pub const EV_SYN: u16 = 0x00;
/// Key / button.
pub const EV_KEY: u16 = 0x01;
/// Absolute axis.
pub const EV_ABS: u16 = 0x03;
/// Largest event type the kernel defines.
const EV_MAX: u16 = 0x1f;
/// First button code mapped (BTN_MISC).
const BTN_MISC: u16 = 0x100;

/// Size of one event on 64-bit Linux, bytes.
pub const INPUT_EVENT_LEN: usize = 24;

/// One evdev event.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InputEvent {
    /// Timestamp, s.
    pub sec: i64,
    /// Timestamp, µs.
    pub usec: i64,
    /// Event type (`EV_*`).
    pub kind: u16,
    /// Event code (`ABS_*`, `BTN_*`, …).
    pub code: u16,
    /// Value.
    pub value: i32,
}

impl InputEvent {
    /// Decode 24 bytes (no validation).
    pub fn from_bytes(b: &[u8; INPUT_EVENT_LEN]) -> InputEvent {
        let i64_at = |o: usize| {
            let mut x = [0u8; 8];
            x.copy_from_slice(&b[o..o + 8]);
            i64::from_le_bytes(x)
        };
        InputEvent {
            sec: i64_at(0),
            usec: i64_at(8),
            kind: u16::from_le_bytes([b[16], b[17]]),
            code: u16::from_le_bytes([b[18], b[19]]),
            value: i32::from_le_bytes([b[20], b[21], b[22], b[23]]),
        }
    }

    /// Encode to 24 bytes (tests, simulators).
    pub fn to_bytes(self) -> [u8; INPUT_EVENT_LEN] {
        let mut b = [0u8; INPUT_EVENT_LEN];
        b[0..8].copy_from_slice(&self.sec.to_le_bytes());
        b[8..16].copy_from_slice(&self.usec.to_le_bytes());
        b[16..18].copy_from_slice(&self.kind.to_le_bytes());
        b[18..20].copy_from_slice(&self.code.to_le_bytes());
        b[20..24].copy_from_slice(&self.value.to_le_bytes());
        b
    }

    /// An `EV_ABS` event.
    pub fn abs(code: u16, value: i32) -> InputEvent {
        InputEvent {
            kind: EV_ABS,
            code,
            value,
            ..InputEvent::default()
        }
    }

    /// An `EV_KEY` event.
    pub fn key(code: u16, pressed: bool) -> InputEvent {
        InputEvent {
            kind: EV_KEY,
            code,
            value: i32::from(pressed),
            ..InputEvent::default()
        }
    }

    /// Check the type and a key's value.
    pub fn validate(&self) -> Result<(), RejectReason> {
        match self.kind {
            EV_KEY if !(0..=2).contains(&self.value) => Err(RejectReason::ButtonValue),
            k if k > EV_MAX => Err(RejectReason::EventType),
            _ => Ok(()),
        }
    }

    /// Apply a valid event to `s` (events other than axes 0–255 and
    /// buttons 0x100–0x1ff change nothing).
    pub fn apply(&self, s: &mut JoystickState) {
        match self.kind {
            EV_ABS if self.code < 256 => {
                let n = usize::from(self.code);
                s.axes[n] = self.value;
                s.axis_seen[n] = true;
            }
            EV_KEY if (BTN_MISC..BTN_MISC + 256).contains(&self.code) => {
                s.buttons[usize::from(self.code - BTN_MISC)] = self.value != 0;
            }
            _ => {}
        }
    }
}

/// Reassembles and validates evdev events from a byte stream.
#[derive(Debug, Clone, Default)]
pub struct EvdevReader {
    partial: [u8; INPUT_EVENT_LEN],
    have: usize,
}

impl EvdevReader {
    /// A reader with no partial event.
    pub fn new() -> Self {
        Self::default()
    }

    /// Drop a partial event.
    pub fn reset(&mut self) {
        self.have = 0;
    }

    /// Bytes of a partial event kept for the next feed.
    pub fn pending(&self) -> usize {
        self.have
    }

    /// Feed bytes; valid events go to `on_event`, invalid ones are counted.
    /// Returns the number of valid events.
    pub fn feed(
        &mut self,
        mut bytes: &[u8],
        counters: &mut SourceCounters,
        mut on_event: impl FnMut(&InputEvent),
    ) -> usize {
        let mut n = 0;
        while !bytes.is_empty() {
            let take = (INPUT_EVENT_LEN - self.have).min(bytes.len());
            self.partial[self.have..self.have + take].copy_from_slice(&bytes[..take]);
            self.have += take;
            bytes = &bytes[take..];
            if self.have < INPUT_EVENT_LEN {
                break;
            }
            self.have = 0;
            let e = InputEvent::from_bytes(&self.partial);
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
    fn layout_and_apply() {
        let e = InputEvent {
            sec: 1,
            usec: 2,
            kind: EV_ABS,
            code: 1,
            value: -70000,
        };
        let b = e.to_bytes();
        assert_eq!(&b[16..20], &[3, 0, 1, 0]);
        assert_eq!(InputEvent::from_bytes(&b), e);
        let mut s = JoystickState::default();
        e.apply(&mut s);
        assert_eq!((s.axes[1], s.axis_seen[1]), (-70000, true));
        InputEvent::key(0x120, true).apply(&mut s);
        assert!(s.buttons[0x20]);
        // Keyboard keys and high ABS codes change nothing.
        let before = s;
        InputEvent::key(30, true).apply(&mut s);
        InputEvent::abs(0x3ff, 5).apply(&mut s);
        assert_eq!(s, before);
    }

    #[test]
    fn invalid_are_counted() {
        let mut r = EvdevReader::new();
        let mut c = SourceCounters::default();
        let mut bad_type = InputEvent::abs(0, 1);
        bad_type.kind = 0x20;
        let mut bad_key = InputEvent::key(0x120, true);
        bad_key.value = 3;
        let syn = InputEvent::default();
        let mut bytes = Vec::new();
        for e in [bad_type, bad_key, syn] {
            bytes.extend_from_slice(&e.to_bytes());
        }
        let mut seen = 0;
        for ch in bytes.chunks(5) {
            r.feed(ch, &mut c, |_| seen += 1);
        }
        assert_eq!(seen, 1);
        assert_eq!(c.rejected(RejectReason::EventType), 1);
        assert_eq!(c.rejected(RejectReason::ButtonValue), 1);
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(
            chunks in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..60), 0..20)
        ) {
            let mut r = EvdevReader::new();
            let mut c = SourceCounters::default();
            let mut s = JoystickState::default();
            let mut total = 0usize;
            for ch in &chunks {
                total += ch.len();
                r.feed(ch, &mut c, |e| e.apply(&mut s));
            }
            prop_assert_eq!(r.pending(), total % INPUT_EVENT_LEN);
            prop_assert_eq!(c.accepted + c.rejected_total(), (total / INPUT_EVENT_LEN) as u64);
        }
    }
}
