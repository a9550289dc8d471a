//! A FIFO stands in for `/dev/input/js0`: `js_event` bytes written to it
//! come out of the joystick source as the expected steering, pedal torque
//! and brake; closing the writer (end of file, as an unplugged device's read
//! error) makes the source publish the safe neutral, flagged; opening the
//! FIFO again resumes.
//!
//! The writer opens the FIFO read-write (on Linux that never blocks and
//! counts as a writer), so the test needs no thread.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use hexacue_common::config::input::JoystickConfig;
use hexacue_common::wire::DriverInput;
use hexacue_input::source::{
    JoystickSource, JsEvent, RejectReason, Source, SourceFlags, SourceFrame, SourceOutput,
    JS_EVENT_INIT,
};
use nix::sys::stat::Mode;

const FRAME_NS: u64 = 20_000_000;

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("hexacue-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("temp dir");
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn driver(f: &SourceFrame) -> DriverInput {
    match f.output {
        SourceOutput::Driver(d) => d,
        SourceOutput::Motion(_) => panic!("the joystick gives driver input"),
    }
}

fn open_writer(path: &PathBuf) -> File {
    OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .expect("open FIFO")
}

fn write_events(w: &mut File, events: &[JsEvent]) {
    let mut bytes = Vec::new();
    for e in events {
        bytes.extend_from_slice(&e.to_bytes());
    }
    w.write_all(&bytes).expect("write");
}

/// Poll frame by frame until `pred` holds (at most 2 s of wall time).
fn poll_until(
    src: &mut JoystickSource,
    now: &mut u64,
    pred: impl Fn(&SourceFrame) -> bool,
) -> SourceFrame {
    let deadline = Instant::now() + Duration::from_secs(2);
    loop {
        *now += FRAME_NS;
        let f = src.poll(*now);
        if pred(&f) {
            return f;
        }
        assert!(Instant::now() < deadline, "condition not reached: {f:?}");
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn fifo_events_map_then_close_is_neutral_then_reopen_resumes() {
    let dir = TempDir::new("js");
    let path = dir.0.join("js0");
    nix::unistd::mkfifo(&path, Mode::S_IRUSR | Mode::S_IWUSR).expect("mkfifo");
    let cfg = JoystickConfig {
        device: path.display().to_string(),
        reopen_interval_s: 0.1,
        brake_button: 2,
        ..JoystickConfig::default()
    };
    let mut src = JoystickSource::new(&cfg);
    let mut w = open_writer(&path);
    let mut now = 1_000_000_000;

    // Open, nothing written yet: neutral, no signal.
    let f = src.poll(now);
    assert!(src.is_open());
    assert!(f.flags.has(SourceFlags::NEUTRAL | SourceFlags::NO_SIGNAL));
    assert!(!f.flags.has(SourceFlags::DEVICE_LOST));
    assert_eq!(driver(&f).brake, cfg.lost_brake);

    // The initial state as the kernel reports it, then half left, 3/4 pedal.
    let mut init = JsEvent::axis(0, 0);
    init.kind |= JS_EVENT_INIT;
    write_events(
        &mut w,
        &[init, JsEvent::axis(0, -16384), JsEvent::axis(1, -24575)],
    );
    // Write one event split over two writes: the reader keeps the partial one.
    let b = JsEvent::axis(0, -32767).to_bytes();
    let f = poll_until(&mut src, &mut now, |f| f.counters.accepted == 3);
    let d = driver(&f);
    assert_eq!(f.flags.0, 0);
    let x: f64 = (16384.0 / 32767.0 - 0.05) / 0.95;
    let steer = ((0.7 * x + 0.3 * x * x * x) * cfg.steer_max_deg).to_radians();
    assert!(
        (d.steer_rad - steer).abs() < 1e-9,
        "{} vs {steer}",
        d.steer_rad
    );
    let pedal = (24575.0 / 32767.0 - 0.05) / 0.95 * cfg.pedal_torque_max_nm;
    assert!((d.pedal_torque_nm - pedal).abs() < 1e-9);
    assert_eq!(d.brake, 0.0);
    w.write_all(&b[..5]).expect("write");
    let f = poll_until(&mut src, &mut now, |_| true);
    assert_eq!(f.counters.accepted, 3, "half an event is not an event");
    w.write_all(&b[5..]).expect("write");
    let f = poll_until(&mut src, &mut now, |f| f.counters.accepted == 4);
    assert!((driver(&f).steer_rad - cfg.steer_max_deg.to_radians()).abs() < 1e-9);

    // The brake button brakes fully and cuts the torque.
    write_events(&mut w, &[JsEvent::button(2, true)]);
    let f = poll_until(&mut src, &mut now, |f| f.counters.accepted == 5);
    assert_eq!((driver(&f).pedal_torque_nm, driver(&f).brake), (0.0, 1.0));
    write_events(&mut w, &[JsEvent::button(2, false)]);
    let f = poll_until(&mut src, &mut now, |f| f.counters.accepted == 6);
    assert!(driver(&f).pedal_torque_nm > 0.0);

    // Hostile events are counted and change nothing.
    let mut bad_type = JsEvent::axis(0, 1000);
    bad_type.kind = 0x40;
    let mut bad_button = JsEvent::button(2, true);
    bad_button.value = -7;
    let before = driver(&f);
    write_events(&mut w, &[bad_type, bad_button]);
    let f = poll_until(&mut src, &mut now, |f| f.counters.rejected_total() == 2);
    assert_eq!(f.counters.rejected(RejectReason::EventType), 1);
    assert_eq!(f.counters.rejected(RejectReason::ButtonValue), 1);
    assert_eq!(driver(&f), before);

    // The writer goes away: end of file → device lost, safe neutral.
    drop(w);
    let f = poll_until(&mut src, &mut now, |f| {
        f.flags.has(SourceFlags::DEVICE_LOST)
    });
    let d = driver(&f);
    assert_eq!((d.steer_rad, d.pedal_torque_nm, d.brake), (0.0, 0.0, 1.0));
    assert!(f.flags.has(SourceFlags::NEUTRAL));
    assert_eq!(f.counters.lost, 1);

    // A writer again: re-opened at the interval; neutral until the first
    // event, then live again.
    let mut w = open_writer(&path);
    let f = poll_until(&mut src, &mut now, |f| {
        !f.flags.has(SourceFlags::DEVICE_LOST)
    });
    assert!(f.flags.has(SourceFlags::NO_SIGNAL | SourceFlags::NEUTRAL));
    assert!(f.counters.reopens >= 1);
    write_events(&mut w, &[JsEvent::axis(1, -32767)]);
    let f = poll_until(&mut src, &mut now, |f| f.flags.0 == 0);
    let d = driver(&f);
    assert!((d.pedal_torque_nm - cfg.pedal_torque_max_nm).abs() < 1e-9);
    assert_eq!(
        d.steer_rad, 0.0,
        "state was reset on loss; axis 0 not reported yet"
    );
}

#[test]
fn fifo_evdev_events_map_with_device_ranges() {
    use hexacue_common::config::input::{AxisConfig, AxisMode, DeviceFormat};
    use hexacue_input::source::InputEvent;

    let dir = TempDir::new("evdev");
    let path = dir.0.join("event0");
    nix::unistd::mkfifo(&path, Mode::S_IRUSR | Mode::S_IWUSR).expect("mkfifo");
    let d = JoystickConfig::default();
    // A wheel-like device: ABS_X 0…1023 steers, ABS_Z 0…255 is the
    // throttle pedal, BTN_TRIGGER (0x120 → button 32) brakes.
    let cfg = JoystickConfig {
        device: path.display().to_string(),
        format: DeviceFormat::Evdev,
        reopen_interval_s: 0.1,
        steer: AxisConfig {
            min: 0,
            center: 512,
            max: 1023,
            dead_zone: 0.0,
            expo: 0.0,
            ..d.steer.clone()
        },
        pedal: AxisConfig {
            axis: 2,
            mode: AxisMode::Unipolar,
            min: 0,
            center: 0,
            max: 255,
            dead_zone: 0.0,
            invert: false,
            expo: 0.0,
        },
        brake: AxisConfig {
            axis: -1,
            ..d.brake.clone()
        },
        brake_button: 32,
        ..d
    };
    let mut src = JoystickSource::new(&cfg);
    let mut w = open_writer(&path);
    let mut now = 0;
    let mut bytes = Vec::new();
    for e in [
        InputEvent::abs(0, 512 - 256),
        InputEvent::abs(2, 51),
        InputEvent::default(), // EV_SYN
    ] {
        bytes.extend_from_slice(&e.to_bytes());
    }
    w.write_all(&bytes).expect("write");
    let f = poll_until(&mut src, &mut now, |f| f.counters.accepted == 3);
    let dr = driver(&f);
    // Half left (inverted: raw below center steers left = positive).
    let half = 256.0 / 512.0 * cfg.steer_max_deg;
    assert!((dr.steer_rad - half.to_radians()).abs() < 1e-9, "{dr:?}");
    assert!((dr.pedal_torque_nm - 0.2 * cfg.pedal_torque_max_nm).abs() < 1e-9);
    w.write_all(&InputEvent::key(0x120, true).to_bytes())
        .expect("write");
    let f = poll_until(&mut src, &mut now, |f| f.counters.accepted == 4);
    assert_eq!((driver(&f).pedal_torque_nm, driver(&f).brake), (0.0, 1.0));
    drop(w);
    let f = poll_until(&mut src, &mut now, |f| {
        f.flags.has(SourceFlags::DEVICE_LOST)
    });
    assert_eq!(driver(&f).brake, cfg.lost_brake);
}
