//! The evdev reader on an arbitrary byte stream in arbitrary chunks (the
//! first byte of each chunk is its length): never panics, keeps exactly the
//! partial event, and the mapped driver input stays within its ranges.
#![no_main]

use hexacue_common::config::input::{DeviceFormat, JoystickConfig};
use hexacue_input::source::js_event::JoystickState;
use hexacue_input::source::{EvdevReader, JoystickMapping, SourceCounters};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let cfg = JoystickConfig {
        format: DeviceFormat::Evdev,
        brake_button: 32,
        ..JoystickConfig::default()
    };
    let m = JoystickMapping::new(&cfg);
    let mut r = EvdevReader::new();
    let mut c = SourceCounters::default();
    let mut s = JoystickState::default();
    let mut total = 0usize;
    let mut rest = data;
    while let Some((&head, tail)) = rest.split_first() {
        let len = usize::from(head).min(tail.len());
        let (chunk, tail) = tail.split_at(len);
        rest = tail;
        total += chunk.len();
        r.feed(chunk, &mut c, |e| e.apply(&mut s));
        let d = m.driver_input(&s);
        assert!(d.steer_rad.abs() <= cfg.steer_max_deg.to_radians() + 1e-12);
        assert!((0.0..=cfg.pedal_torque_max_nm).contains(&d.pedal_torque_nm));
        assert!((0.0..=1.0).contains(&d.brake));
    }
    assert_eq!(r.pending(), total % 24);
    assert_eq!(c.accepted + c.rejected_total(), (total / 24) as u64);
});
