//! Frames, poses and rotations (ISO 8855: x forward, y left, z up;
//! roll about x, pitch about y, yaw about z; `R = Rz(yaw)·Ry(pitch)·Rx(roll)`
//! maps body to base/world).

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Platform (or vehicle) pose: translation in metres relative to the neutral
/// pose, orientation as roll/pitch/yaw in radians with `R = Rz·Ry·Rx`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Surge, m (forward positive).
    pub x_m: f64,
    /// Sway, m (left positive).
    pub y_m: f64,
    /// Heave, m (up positive).
    pub z_m: f64,
    /// Roll about x, rad (right side down positive).
    pub roll_rad: f64,
    /// Pitch about y, rad (nose down positive).
    pub pitch_rad: f64,
    /// Yaw about z, rad (nose left positive).
    pub yaw_rad: f64,
}

/// Names of the six pose axes, in [`Pose::to_array`] order.
pub const POSE_AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

impl Pose {
    /// The neutral pose (all zero).
    pub const NEUTRAL: Pose = Pose {
        x_m: 0.0,
        y_m: 0.0,
        z_m: 0.0,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
    };

    /// `[x, y, z, roll, pitch, yaw]`.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.x_m,
            self.y_m,
            self.z_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ]
    }

    /// From `[x, y, z, roll, pitch, yaw]`.
    pub fn from_array(a: [f64; 6]) -> Self {
        Pose {
            x_m: a[0],
            y_m: a[1],
            z_m: a[2],
            roll_rad: a[3],
            pitch_rad: a[4],
            yaw_rad: a[5],
        }
    }

    /// Translation vector, m.
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::new(self.x_m, self.y_m, self.z_m)
    }

    /// Rotation body → base, `Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn rotation(&self) -> Rotation3<f64> {
        rotation_rpy(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// `Rz(yaw)·Ry(pitch)·Rx(roll)` (ISO 8855 / aerospace z-y-x order).
pub fn rotation_rpy(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    // nalgebra's from_euler_angles(roll, pitch, yaw) is exactly Rz·Ry·Rx.
    Rotation3::from_euler_angles(roll, pitch, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_order_is_z_y_x() {
        let (r, p, y) = (0.1, -0.2, 0.3);
        let expect = Rotation3::from_axis_angle(&Vector3::z_axis(), y)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), r);
        let got = rotation_rpy(r, p, y);
        assert!((got.matrix() - expect.matrix()).norm() < 1e-12);
    }

    #[test]
    fn positive_roll_lowers_right_side() {
        // Right side is -y; positive roll about +x moves -y downwards.
        let right = Vector3::new(0.0, -1.0, 0.0);
        let moved = rotation_rpy(0.1, 0.0, 0.0) * right;
        assert!(moved.z < 0.0);
    }

    #[test]
    fn positive_pitch_lowers_nose() {
        let nose = Vector3::new(1.0, 0.0, 0.0);
        let moved = rotation_rpy(0.0, 0.1, 0.0) * nose;
        assert!(moved.z < 0.0);
    }
}
