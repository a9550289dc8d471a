//! Shared helpers of the input tests: a synthetic car streaming OutSim.

#![allow(dead_code)]

use hexacue_input::source::OutSimPacket;

/// A car on level ground, heading `heading_rad` (LFS: anticlockwise from +Y),
/// accelerating at `accel_mps2` along its heading from `v0_mps` at game time
/// `t0_ms`, starting at LFS world position `p0_m` (X, Y).
#[derive(Debug, Clone, Copy)]
pub struct Car {
    pub heading_rad: f32,
    pub accel_mps2: f64,
    pub v0_mps: f64,
    pub p0_m: [f64; 2],
    pub t0_ms: u32,
}

impl Car {
    pub fn new(heading_rad: f32, accel_mps2: f64) -> Self {
        Car {
            heading_rad,
            accel_mps2,
            v0_mps: 5.0,
            p0_m: [100.0, -200.0],
            t0_ms: 1_000,
        }
    }

    /// The packet at game time `t_ms` (≥ `t0_ms`).
    pub fn packet(&self, t_ms: u32) -> OutSimPacket {
        let t = f64::from(t_ms.wrapping_sub(self.t0_ms)) * 1e-3;
        let (s, c) = f64::from(self.heading_rad).sin_cos();
        let dir = [-s, c];
        let v = self.v0_mps + self.accel_mps2 * t;
        let d = self.v0_mps * t + 0.5 * self.accel_mps2 * t * t;
        let fix = |m: f64| (m * 65536.0).round() as i32;
        OutSimPacket {
            time_ms: t_ms,
            ang_vel: [0.0; 3],
            heading: self.heading_rad,
            pitch: 0.0,
            roll: 0.0,
            accel: [
                (self.accel_mps2 * dir[0]) as f32,
                (self.accel_mps2 * dir[1]) as f32,
                0.0,
            ],
            vel: [(v * dir[0]) as f32, (v * dir[1]) as f32, 0.0],
            pos: [
                fix(self.p0_m[0] + d * dir[0]),
                fix(self.p0_m[1] + d * dir[1]),
                0,
            ],
            id: None,
        }
    }

    /// The packet encoded as sent (64 bytes, or 68 with an ID).
    pub fn bytes(&self, t_ms: u32) -> Vec<u8> {
        let mut b = [0u8; 68];
        let n = self.packet(t_ms).encode(&mut b);
        b[..n].to_vec()
    }
}

/// Frame period, ns.
pub const FRAME_NS: u64 = 20_000_000;
