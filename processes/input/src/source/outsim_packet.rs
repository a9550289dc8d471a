//! The classic OutSim packet (Live for Speed's `OutSimPack`) and its
//! conversion to ISO 8855. Layout, frames and sources: `docs/outsim.md`.
//!
//! ```text
//! off size  field
//!   0  4    u32 Time        ms (to check order)
//!   4 12    f32 AngVel[3]   rad/s, world frame X, Y, Z
//!  16  4    f32 Heading     rad, anticlockwise from above (about Z); 0 = facing +Y
//!  20  4    f32 Pitch       rad, anticlockwise from right (about X): nose up +
//!  24  4    f32 Roll        rad, anticlockwise from front (about Y): right side down +
//!  28 12    f32 Accel[3]    m/s², world frame, gravity not included
//!  40 12    f32 Vel[3]      m/s, world frame
//!  52 12    i32 Pos[3]      1/65536 m, world frame
//!  64  4    i32 ID          only when the game's "OutSim ID" is not 0
//! ```
//! All little-endian; LFS world axes X right (east), Y forward (north), Z up.
//! hexacue's world is ISO 8855 with x along LFS's +Y: `x = Y, y = −X, z = Z`
//! (a rotation by 90° about z, so vectors keep their handedness).

use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::frames::rotation_rpy;
use nalgebra::Vector3;

use super::telemetry_guard::MotionSample;
use super::RejectReason;

/// Size of a packet without ID, bytes.
pub const OUTSIM_LEN: usize = 64;
/// Size of a packet with ID, bytes.
pub const OUTSIM_LEN_WITH_ID: usize = 68;
/// OutSim2's header (`OutSim Opts` with `OSO_HEADER`): not this format.
const OUTSIM2_HEADER: [u8; 4] = *b"LFST";
/// Position fixed point: 1 m = 65536.
const POS_SCALE: f64 = 65536.0;

/// One classic OutSim packet, as sent (LFS axes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OutSimPacket {
    /// Game time, ms.
    pub time_ms: u32,
    /// Angular velocity, rad/s, world X, Y, Z.
    pub ang_vel: [f32; 3],
    /// Heading, rad (anticlockwise from above; 0 faces +Y).
    pub heading: f32,
    /// Pitch, rad (anticlockwise from the right: nose up positive).
    pub pitch: f32,
    /// Roll, rad (anticlockwise from the front: right side down positive).
    pub roll: f32,
    /// Acceleration without gravity, m/s², world X, Y, Z.
    pub accel: [f32; 3],
    /// Velocity, m/s, world X, Y, Z.
    pub vel: [f32; 3],
    /// Position, 1/65536 m, world X, Y, Z.
    pub pos: [i32; 3],
    /// The OutSim ID, in 68-byte packets.
    pub id: Option<i32>,
}

fn f32_at(b: &[u8], off: usize) -> f32 {
    f32::from_le_bytes([b[off], b[off + 1], b[off + 2], b[off + 3]])
}

fn i32_at(b: &[u8], off: usize) -> i32 {
    i32::from_le_bytes([b[off], b[off + 1], b[off + 2], b[off + 3]])
}

impl OutSimPacket {
    /// Parse one datagram: exactly 64 or 68 bytes, every float finite.
    pub fn parse(b: &[u8]) -> Result<OutSimPacket, RejectReason> {
        match b.len() {
            n if n < OUTSIM_LEN => return Err(RejectReason::TooShort),
            n if n > OUTSIM_LEN_WITH_ID => return Err(RejectReason::Oversized),
            OUTSIM_LEN | OUTSIM_LEN_WITH_ID => {}
            _ => return Err(RejectReason::WrongLength),
        }
        if b[..4] == OUTSIM2_HEADER {
            return Err(RejectReason::WrongVersion);
        }
        let v3 = |off: usize| [f32_at(b, off), f32_at(b, off + 4), f32_at(b, off + 8)];
        let p = OutSimPacket {
            time_ms: u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            ang_vel: v3(4),
            heading: f32_at(b, 16),
            pitch: f32_at(b, 20),
            roll: f32_at(b, 24),
            accel: v3(28),
            vel: v3(40),
            pos: [i32_at(b, 52), i32_at(b, 56), i32_at(b, 60)],
            id: (b.len() == OUTSIM_LEN_WITH_ID).then(|| i32_at(b, 64)),
        };
        if !p.floats().iter().all(|v| v.is_finite()) {
            return Err(RejectReason::NonFinite);
        }
        Ok(p)
    }

    /// Encode into `out`; returns the length (64, or 68 with an ID).
    pub fn encode(&self, out: &mut [u8; OUTSIM_LEN_WITH_ID]) -> usize {
        out[0..4].copy_from_slice(&self.time_ms.to_le_bytes());
        for (i, v) in self.floats().iter().enumerate() {
            out[4 + 4 * i..8 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        for (i, v) in self.pos.iter().enumerate() {
            out[52 + 4 * i..56 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        match self.id {
            Some(id) => {
                out[64..68].copy_from_slice(&id.to_le_bytes());
                OUTSIM_LEN_WITH_ID
            }
            None => OUTSIM_LEN,
        }
    }

    /// The 12 floats in wire order.
    fn floats(&self) -> [f32; 12] {
        let (w, a, v) = (self.ang_vel, self.accel, self.vel);
        [
            w[0],
            w[1],
            w[2],
            self.heading,
            self.pitch,
            self.roll,
            a[0],
            a[1],
            a[2],
            v[0],
            v[1],
            v[2],
        ]
    }

    /// Every motion field (all but time and ID) is zero.
    pub fn is_all_zero_motion(&self) -> bool {
        self.floats().iter().all(|v| *v == 0.0) && self.pos == [0; 3]
    }

    /// Same motion content (all but time and ID) as `other`, bit for bit.
    pub fn same_motion(&self, other: &OutSimPacket) -> bool {
        self.pos == other.pos
            && self
                .floats()
                .iter()
                .zip(other.floats().iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// The packet in hexacue's frames (ISO 8855, SI; `docs/outsim.md`):
    ///
    /// - world vectors `(X, Y, Z)` → `(Y, −X, Z)`;
    /// - attitude `roll = Roll`, `pitch = −Pitch`, `yaw = Heading`, so that
    ///   `R = Rz(yaw)·Ry(pitch)·Rx(roll)` maps the vehicle body (x forward,
    ///   y left, z up) to the world;
    /// - specific force in the body frame `f = Rᵀ·(a + (0, 0, g))`, angular
    ///   velocity in the body frame `ω = Rᵀ·ω_world`, forward speed
    ///   `(Rᵀ·v)_x`.
    pub fn to_sample(&self) -> MotionSample {
        let iso = |v: [f32; 3]| Vector3::new(f64::from(v[1]), -f64::from(v[0]), f64::from(v[2]));
        let roll = f64::from(self.roll);
        let pitch = -f64::from(self.pitch);
        let yaw = f64::from(self.heading);
        let rt = rotation_rpy(roll, pitch, yaw).inverse();
        let a = iso(self.accel);
        let v = iso(self.vel);
        let f = rt * (a + Vector3::new(0.0, 0.0, GRAVITY_MPS2));
        let w = rt * iso(self.ang_vel);
        let p = [
            f64::from(self.pos[1]) / POS_SCALE,
            -f64::from(self.pos[0]) / POS_SCALE,
            f64::from(self.pos[2]) / POS_SCALE,
        ];
        MotionSample {
            time_ms: self.time_ms,
            specific_force_mps2: [f.x, f.y, f.z],
            angular_velocity_rad_s: [w.x, w.y, w.z],
            accel_world_mps2: [a.x, a.y, a.z],
            velocity_world_mps: [v.x, v.y, v.z],
            position_m: p,
            attitude_rad: [roll, pitch, yaw],
            speed_mps: (rt * v).x,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn packet() -> OutSimPacket {
        OutSimPacket {
            time_ms: 1234,
            ang_vel: [0.1, -0.2, 0.3],
            heading: 0.5,
            pitch: -0.05,
            roll: 0.02,
            accel: [1.0, 2.0, -0.5],
            vel: [3.0, 20.0, 0.0],
            pos: [65536 * 10, -65536 * 5, 65536],
            id: Some(7),
        }
    }

    #[test]
    fn encode_parse_round_trip_with_and_without_id() {
        let mut buf = [0u8; OUTSIM_LEN_WITH_ID];
        let p = packet();
        assert_eq!(p.encode(&mut buf), 68);
        assert_eq!(OutSimPacket::parse(&buf), Ok(p));
        let q = OutSimPacket { id: None, ..p };
        assert_eq!(q.encode(&mut buf), 64);
        assert_eq!(OutSimPacket::parse(&buf[..64]), Ok(q));
        // Field offsets as documented.
        assert_eq!(&buf[0..4], &1234u32.to_le_bytes());
        assert_eq!(&buf[16..20], &0.5f32.to_le_bytes());
        assert_eq!(&buf[52..56], &(65536 * 10i32).to_le_bytes());
    }

    #[test]
    fn bad_sizes_header_and_nan_are_rejected() {
        let mut buf = [0u8; OUTSIM_LEN_WITH_ID];
        packet().encode(&mut buf);
        assert_eq!(OutSimPacket::parse(&buf[..63]), Err(RejectReason::TooShort));
        assert_eq!(
            OutSimPacket::parse(&buf[..66]),
            Err(RejectReason::WrongLength)
        );
        assert_eq!(
            OutSimPacket::parse(&[0u8; 69]),
            Err(RejectReason::Oversized)
        );
        let mut lfst = buf;
        lfst[..4].copy_from_slice(b"LFST");
        assert_eq!(OutSimPacket::parse(&lfst), Err(RejectReason::WrongVersion));
        let mut nan = buf;
        nan[28..32].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(OutSimPacket::parse(&nan), Err(RejectReason::NonFinite));
        let mut inf = buf;
        inf[16..20].copy_from_slice(&f32::INFINITY.to_le_bytes());
        assert_eq!(OutSimPacket::parse(&inf), Err(RejectReason::NonFinite));
    }

    #[test]
    fn at_rest_level_is_plus_g() {
        let s = OutSimPacket::default().to_sample();
        assert_eq!(s.specific_force_mps2, [0.0, 0.0, GRAVITY_MPS2]);
        assert_eq!(s.angular_velocity_rad_s, [0.0; 3]);
    }

    #[test]
    fn forward_acceleration_is_positive_fx_at_any_heading() {
        for heading in [0.0f32, 0.7, 2.0, -2.5] {
            // Forward in LFS's world at heading h is (−sin h, cos h, 0).
            let (s, c) = heading.sin_cos();
            let p = OutSimPacket {
                heading,
                accel: [-3.0 * s, 3.0 * c, 0.0],
                vel: [-10.0 * s, 10.0 * c, 0.0],
                ..OutSimPacket::default()
            };
            let m = p.to_sample();
            let f = m.specific_force_mps2;
            assert!((f[0] - 3.0).abs() < 1e-5, "{heading}: {f:?}");
            assert!(f[1].abs() < 1e-5 && (f[2] - GRAVITY_MPS2).abs() < 1e-5);
            assert!((m.speed_mps - 10.0).abs() < 1e-5);
            assert!((m.attitude_rad[2] - f64::from(heading)).abs() < 1e-7);
        }
    }

    #[test]
    fn left_turn_and_nose_up_and_right_roll_signs() {
        // Anticlockwise yaw rate (left turn) → ω_z > 0 in ISO 8855.
        let p = OutSimPacket {
            ang_vel: [0.0, 0.0, 0.4],
            ..OutSimPacket::default()
        };
        assert!((p.to_sample().angular_velocity_rad_s[2] - 0.4).abs() < 1e-7);
        // Centripetal acceleration to the left (world −X at heading 0) → f_y > 0.
        let p = OutSimPacket {
            accel: [-2.0, 0.0, 0.0],
            ..OutSimPacket::default()
        };
        assert!((p.to_sample().specific_force_mps2[1] - 2.0).abs() < 1e-6);
        // LFS nose-up pitch is a negative ISO pitch; the body x axis then
        // points up, so f_x > 0 (what tilt coordination uses for a forward
        // acceleration).
        let p = OutSimPacket {
            pitch: 0.1,
            ..OutSimPacket::default()
        };
        let s = p.to_sample();
        assert!((s.attitude_rad[1] + 0.1).abs() < 1e-7);
        assert!(s.specific_force_mps2[0] > 0.0);
        // Right side down (positive roll): gravity's body y component is +.
        let p = OutSimPacket {
            roll: 0.1,
            ..OutSimPacket::default()
        };
        assert!(p.to_sample().specific_force_mps2[1] > 0.0);
    }

    #[test]
    fn world_position_maps_y_forward_to_x() {
        let p = OutSimPacket {
            pos: [65536, 2 * 65536, 3 * 65536],
            ..OutSimPacket::default()
        };
        assert_eq!(p.to_sample().position_m, [2.0, -1.0, 3.0]);
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            if let Ok(p) = OutSimPacket::parse(&bytes) {
                prop_assert!(bytes.len() == 64 || bytes.len() == 68);
                let s = p.to_sample();
                // Finite f32 stay finite in f64 through the rotation.
                prop_assert!(s.specific_force_mps2.iter().chain(&s.angular_velocity_rad_s).all(|v| v.is_finite()));
            }
        }
    }
}
