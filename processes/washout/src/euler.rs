//! Elementary rotations from a pose's sines and cosines, evaluated once per
//! pose (ISO 8855: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`).

use hexacue_common::Pose;
use nalgebra::{Matrix3, Vector3};

/// `R_AXIS(θ)·v` from `(sin θ, cos θ)`; `(−sin θ, cos θ)` gives `R_AXISᵀ·v`.
/// Four multiplications instead of a 3×3 product.
#[inline(always)]
pub(crate) fn rotate<const AXIS: usize>((s, c): (f64, f64), v: &Vector3<f64>) -> Vector3<f64> {
    match AXIS {
        0 => Vector3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z),
        1 => Vector3::new(c * v.x + s * v.z, v.y, c * v.z - s * v.x),
        _ => Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z),
    }
}

/// `(sin, cos)` of a pose's roll, pitch and yaw, each evaluated once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EulerTrig {
    /// Roll.
    pub roll: (f64, f64),
    /// Pitch.
    pub pitch: (f64, f64),
    /// Yaw.
    pub yaw: (f64, f64),
}

impl EulerTrig {
    /// Of `pose`'s Euler angles.
    pub fn of(pose: &Pose) -> Self {
        EulerTrig {
            roll: pose.roll_rad.sin_cos(),
            pitch: pose.pitch_rad.sin_cos(),
            yaw: pose.yaw_rad.sin_cos(),
        }
    }

    /// `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn matrix(&self) -> Matrix3<f64> {
        let ((sr, cr), (sp, cp), (sy, cy)) = (self.roll, self.pitch, self.yaw);
        Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        )
    }
}

/// The transpose's `(sin, cos)`.
#[inline(always)]
pub(crate) fn inv((s, c): (f64, f64)) -> (f64, f64) {
    (-s, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn elementary_rotations_and_the_matrix_match_nalgebra() {
        let pose = Pose {
            roll_rad: 0.3,
            pitch_rad: -0.2,
            yaw_rad: 1.1,
            ..Pose::NEUTRAL
        };
        let trig = EulerTrig::of(&pose);
        assert!((trig.matrix() - pose.rotation().matrix()).norm() < 1e-15);
        let v = Vector3::new(0.3, -0.7, 0.2);
        let axes = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()];
        let sc = [trig.roll, trig.pitch, trig.yaw];
        for (k, angle) in [0.3, -0.2, 1.1].into_iter().enumerate() {
            let r = Rotation3::from_axis_angle(&axes[k], angle);
            let (got, got_t) = match k {
                0 => (rotate::<0>(sc[k], &v), rotate::<0>(inv(sc[k]), &v)),
                1 => (rotate::<1>(sc[k], &v), rotate::<1>(inv(sc[k]), &v)),
                _ => (rotate::<2>(sc[k], &v), rotate::<2>(inv(sc[k]), &v)),
            };
            assert!((got - r * v).norm() < 1e-15, "axis {k}");
            assert!(
                (got_t - r.inverse() * v).norm() < 1e-15,
                "axis {k} transposed"
            );
        }
    }
}
