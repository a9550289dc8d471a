//! The OutSim parser on arbitrary datagrams: never panics; whatever it
//! accepts converts to finite motion and re-encodes to the same packet.
#![no_main]

use hexacue_input::source::{OutSimPacket, OUTSIM_LEN_WITH_ID};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(p) = OutSimPacket::parse(data) {
        let s = p.to_sample();
        assert!(s.specific_force_mps2.iter().all(|v| v.is_finite()));
        assert!(s.angular_velocity_rad_s.iter().all(|v| v.is_finite()));
        let mut buf = [0u8; OUTSIM_LEN_WITH_ID];
        let n = p.encode(&mut buf);
        assert_eq!(&buf[..n], data);
    }
});
