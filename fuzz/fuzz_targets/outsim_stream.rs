//! A stream of arbitrary datagrams (each prefixed by a length byte and a
//! "new frame" bit) through the parser and the telemetry guard: the output is
//! always finite and never steps by more than the configured slew limit.
#![no_main]

use hexacue_input::source::{GuardConfig, TelemetryGuard, OutSimPacket, SourceCounters};
use libfuzzer_sys::fuzz_target;

const FRAME_NS: u64 = 20_000_000;

fuzz_target!(|data: &[u8]| {
    let cfg = GuardConfig::default();
    let mut guard = TelemetryGuard::new(cfg);
    let mut c = SourceCounters::default();
    let mut now = 0u64;
    let mut last = guard.frame(now, &mut c).0;
    let mut rest = data;
    while let Some((&head, tail)) = rest.split_first() {
        let len = usize::from(head & 0x7f).min(tail.len());
        let (dgram, tail) = tail.split_at(len);
        rest = tail;
        // Short datagrams are padded from a template so that most reach the
        // guard: bytes the fuzzer chose, over a plausible packet.
        let mut buf = [0u8; 64];
        buf[..dgram.len().min(64)].copy_from_slice(&dgram[..dgram.len().min(64)]);
        let parsed = if dgram.len() >= 64 {
            OutSimPacket::parse(dgram)
        } else {
            OutSimPacket::parse(&buf)
        };
        if let Ok(p) = parsed {
            guard.offer(&p.to_sample(), now, &mut c);
        }
        if head & 0x80 != 0 {
            now += FRAME_NS;
            let (m, _) = guard.frame(now, &mut c);
            let dt = FRAME_NS as f64 * 1e-9;
            for k in 0..3 {
                assert!(m.specific_force_mps2[k].is_finite());
                assert!(m.angular_velocity_rad_s[k].is_finite());
                let df = (m.specific_force_mps2[k] - last.specific_force_mps2[k]).abs();
                assert!(df <= cfg.force_rate_max_mps3 * dt + 1e-9, "step {df}");
                let dw = (m.angular_velocity_rad_s[k] - last.angular_velocity_rad_s[k]).abs();
                assert!(dw <= cfg.angular_accel_max_rad_s2 * dt + 1e-9, "step {dw}");
            }
            last = m;
        }
    }
});
