//! OutSim over real UDP on 127.0.0.1: an in-test sender streams a car
//! accelerating forward at 100 Hz; the source's resampled vehicle motion
//! shows f_x > 0 (ISO 8855); stopping the sender decays the motion to rest,
//! flagged. Garbage of every kind changes nothing and is counted, and so
//! are datagrams from a sender that is not allowed.
//!
//! Time is the test's: each frame the sender sends two packets (10 ms of
//! game time each), the test waits until they are in the socket, then polls
//! the source at the next 20 ms frame time.

use crate::common;

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use common::{Car, FRAME_NS};
use hexacue_common::config::input::OutSimConfig;
use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::wire::VehicleMotion;
use hexacue_input::source::{
    Anomaly, OutSimSource, RejectReason, Source, SourceFlags, SourceFrame, SourceOutput,
};

fn motion(f: &SourceFrame) -> VehicleMotion {
    match f.output {
        SourceOutput::Motion(m) => m,
        SourceOutput::Driver(_) => panic!("OutSim gives vehicle motion"),
    }
}

struct Rig {
    src: OutSimSource,
    tx: UdpSocket,
    to: SocketAddr,
    now_ns: u64,
}

impl Rig {
    fn new(cfg: &OutSimConfig) -> Rig {
        let src = OutSimSource::bind(cfg).expect("bind 127.0.0.1:0");
        let to = src.local_addr().expect("bound");
        let tx = UdpSocket::bind("127.0.0.1:0").expect("sender");
        Rig {
            src,
            tx,
            to,
            now_ns: 10_000_000_000,
        }
    }

    /// Send `datagrams`, give loopback a moment to deliver them, poll.
    fn frame(&mut self, datagrams: &[Vec<u8>]) -> SourceFrame {
        for d in datagrams {
            self.tx.send_to(d, self.to).expect("send");
        }
        if !datagrams.is_empty() {
            // Loopback delivers within send_to in practice; 1 ms of margin.
            std::thread::sleep(Duration::from_millis(1));
        }
        self.now_ns += FRAME_NS;
        self.src.poll(self.now_ns)
    }
}

fn config() -> OutSimConfig {
    OutSimConfig {
        bind: "127.0.0.1:0".into(),
        ..OutSimConfig::default()
    }
}

#[test]
fn sustained_forward_acceleration_then_sender_stops() {
    let mut rig = Rig::new(&config());
    let car = Car::new(0.9, 3.0);
    let mut t = car.t0_ms;
    let mut last = None;
    for _ in 0..100 {
        let ds = vec![car.bytes(t + 10), car.bytes(t + 20)];
        t += 20;
        last = Some(rig.frame(&ds));
    }
    let f = last.expect("frames");
    let m = motion(&f);
    assert!(
        (m.specific_force_mps2[0] - 3.0).abs() < 0.01,
        "forward acceleration is f_x > 0: {m:?}"
    );
    assert!(m.specific_force_mps2[1].abs() < 0.01);
    assert!((m.specific_force_mps2[2] - GRAVITY_MPS2).abs() < 0.01);
    assert!(m.speed_mps > 5.0);
    assert_eq!(f.flags.0 & !SourceFlags::HOLDING, 0, "live: {:?}", f.flags);
    assert_eq!(f.counters.accepted, 200);
    assert_eq!(f.counters.rejected_total(), 0);

    // The sender stops: held, then a smooth decay to rest, flagged.
    let mut prev = m.specific_force_mps2[0];
    let mut frames = Vec::new();
    for _ in 0..100 {
        let f = rig.frame(&[]);
        let fx = motion(&f).specific_force_mps2[0];
        assert!(fx <= prev + 1e-12, "decays monotonically");
        assert!(prev - fx < 0.1, "no step: {prev} → {fx}");
        prev = fx;
        frames.push(f);
    }
    let f = frames.last().expect("frames");
    assert!(f.flags.has(SourceFlags::STALE));
    assert_eq!(f.counters.anomaly(Anomaly::Timeout), 1);
    let m = motion(f);
    assert!(m.specific_force_mps2[0].abs() < 1e-9);
    assert!((m.specific_force_mps2[2] - GRAVITY_MPS2).abs() < 1e-9);
}

#[test]
fn garbage_of_every_kind_changes_nothing_and_is_counted() {
    let mut rig = Rig::new(&OutSimConfig {
        expected_id: 5,
        ..config()
    });
    let car = Car::new(0.0, 2.0);
    let with_id = |t: u32| {
        let mut b = [0u8; 68];
        let mut p = car.packet(t);
        p.id = Some(5);
        p.encode(&mut b);
        b.to_vec()
    };
    let mut t = car.t0_ms;
    for _ in 0..60 {
        let ds = vec![with_id(t + 10), with_id(t + 20)];
        t += 20;
        rig.frame(&ds);
    }
    let base = rig.frame(&[with_id(t + 10), with_id(t + 20)]);
    t += 20;
    let m0 = motion(&base);
    assert!((m0.specific_force_mps2[0] - 2.0).abs() < 0.01, "{m0:?}");

    let good = with_id(t + 10);
    let mut nan = good.clone();
    nan[28..32].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut inf = good.clone();
    inf[4..8].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let mut lfst = good.clone();
    lfst[..4].copy_from_slice(b"LFST");
    let mut wrong_id = good.clone();
    wrong_id[64..68].copy_from_slice(&6i32.to_le_bytes());
    let mut absurd = good.clone();
    absurd[28..32].copy_from_slice(&1.0e6f32.to_le_bytes());
    let garbage: Vec<Vec<u8>> = vec![
        vec![],
        vec![0xff; 10],
        good[..63].to_vec(),
        good[..66].to_vec(),
        vec![0x41; 69],
        vec![0x5a; 1500],
        good[..64].to_vec(), // no ID while one is expected
        nan,
        inf,
        lfst,
        wrong_id,
        absurd,
    ];
    let before = base.counters;
    // Only garbage for a few frames (well within the timeout): the output
    // holds exactly.
    let mut f = base;
    for _ in 0..3 {
        f = rig.frame(&garbage);
        assert_eq!(motion(&f).specific_force_mps2, m0.specific_force_mps2);
        assert!(f.flags.has(SourceFlags::HOLDING));
    }
    let c = f.counters;
    assert_eq!(c.accepted, before.accepted, "no garbage accepted");
    let got = |r: RejectReason| c.rejected(r) - before.rejected(r);
    assert_eq!(got(RejectReason::TooShort), 3 * 3);
    assert_eq!(got(RejectReason::WrongLength), 3);
    assert_eq!(got(RejectReason::Oversized), 2 * 3);
    assert_eq!(got(RejectReason::WrongId), 2 * 3);
    assert_eq!(got(RejectReason::NonFinite), 2 * 3);
    assert_eq!(got(RejectReason::WrongVersion), 3);
    assert_eq!(got(RejectReason::OutOfRange), 3);

    // A sender that is not allowed (127.0.0.2 is loopback on Linux; the
    // default list has only 127.0.0.1): good packets, dropped and counted.
    let stranger = UdpSocket::bind("127.0.0.2:0").expect("127.0.0.2");
    for k in 0..5 {
        let mut p = car.packet(t + 10 * k);
        p.accel = [0.0, 9.0, 0.0];
        p.id = Some(5);
        let mut b = [0u8; 68];
        p.encode(&mut b);
        stranger.send_to(&b, rig.to).expect("send");
    }
    let deadline = Instant::now() + Duration::from_secs(1);
    let mut f = rig.frame(&[]);
    while f.counters.rejected(RejectReason::Sender) < 5 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1));
        f = rig.frame(&[]);
    }
    assert_eq!(f.counters.rejected(RejectReason::Sender), 5);
    assert_eq!(motion(&f).specific_force_mps2, m0.specific_force_mps2);

    // Real packets again: the motion goes on.
    let f = rig.frame(&[with_id(t + 10), with_id(t + 20)]);
    assert!(f.counters.accepted > before.accepted);
}
