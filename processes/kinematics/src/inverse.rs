//! Inverse kinematics, the inverse-kinematics Jacobian and its condition
//! number.

use hexacue_common::Pose;
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3};

use crate::StewartPlatform;

impl StewartPlatform {
    /// Platform origin in the base frame: `(x, y, neutral_height + z)`.
    #[inline]
    pub(crate) fn origin(&self, pose: &Pose) -> Vector3<f64> {
        Vector3::new(pose.x_m, pose.y_m, self.neutral_height_m + pose.z_m)
    }

    /// Leg lengths for a rotation and origin already computed.
    #[inline]
    pub(crate) fn legs_from(&self, rot: &Rotation3<f64>, origin: &Vector3<f64>) -> [f64; 6] {
        let mut legs = [0.0; 6];
        for (i, leg) in legs.iter_mut().enumerate() {
            *leg = (origin + rot * self.platform[i] - self.base[i]).norm();
        }
        legs
    }

    /// Leg lengths (joint to joint, m) at `pose`: `|p + R·p_i − b_i|`.
    /// A non-finite pose gives non-finite lengths.
    pub fn inverse(&self, pose: &Pose) -> [f64; 6] {
        self.legs_from(&pose.rotation(), &self.origin(pose))
    }

    /// [`Self::inverse`] with the pose's rotation matrix `R = Rz·Ry·Rx`
    /// already computed by the caller (no trigonometry here).
    pub fn inverse_with_rotation(&self, pose: &Pose, rot: &Matrix3<f64>) -> [f64; 6] {
        self.legs_from(&Rotation3::from_matrix_unchecked(*rot), &self.origin(pose))
    }

    /// Leg lengths and Jacobian at `pose` in one pass.
    pub(crate) fn legs_and_jacobian(&self, pose: &Pose) -> ([f64; 6], Matrix6<f64>) {
        let rot = pose.rotation();
        let origin = self.origin(pose);
        let mut legs = [0.0; 6];
        let mut jac = Matrix6::zeros();
        for i in 0..6 {
            let arm = rot * self.platform[i];
            let leg = origin + arm - self.base[i];
            let len = leg.norm();
            let n = leg / len;
            let m = arm.cross(&n);
            legs[i] = len;
            jac[(i, 0)] = n.x;
            jac[(i, 1)] = n.y;
            jac[(i, 2)] = n.z;
            jac[(i, 3)] = m.x;
            jac[(i, 4)] = m.y;
            jac[(i, 5)] = m.z;
        }
        (legs, jac)
    }

    /// Inverse-kinematics Jacobian at `pose`: row `i` is
    /// `[n_iᵀ, ((R·p_i) × n_i)ᵀ]` with `n_i` the unit leg vector, so that
    /// `l̇ = J·[v; ω]` with `v` the platform origin velocity and `ω` the
    /// angular velocity, both in the base frame (m/s, rad/s).
    pub fn jacobian(&self, pose: &Pose) -> Matrix6<f64> {
        self.legs_and_jacobian(pose).1
    }

    /// 2-norm condition number `σ_max / σ_min` of [`Self::jacobian`]
    /// (unscaled: translation columns are unitless, rotation columns in m).
    /// Infinite at a singularity, NaN for a non-finite pose.
    pub fn condition_number(&self, pose: &Pose) -> f64 {
        let jac = self.jacobian(pose);
        if !jac.iter().all(|v| v.is_finite()) {
            return f64::NAN;
        }
        let sv = jac.singular_values();
        let max = sv.max();
        let min = sv.min();
        if min > 0.0 {
            max / min
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{pose_in_box, rig, test_cfg};
    use proptest::prelude::*;

    /// Joint angles of [`test_cfg`] written out by hand (deg): base pairs at
    /// 0°, 120°, 240° ± 10°; platform pairs at 60°, 180°, 300° ± 15°, leg `i`
    /// going to the neighbouring platform pair.
    const BASE_DEG: [f64; 6] = [-10.0, 10.0, 110.0, 130.0, 230.0, 250.0];
    const PLATFORM_DEG: [f64; 6] = [-45.0, 45.0, 75.0, 165.0, 195.0, 285.0];
    const RB: f64 = 0.65;
    const RP: f64 = 0.45;
    const H: f64 = 0.55;

    fn on_circle(r: f64, deg: f64) -> [f64; 3] {
        let a = deg.to_radians();
        [r * a.cos(), r * a.sin(), 0.0]
    }

    #[test]
    fn joints_match_hand_table() {
        let r = rig();
        for i in 0..6 {
            let b = on_circle(RB, BASE_DEG[i]);
            let p = on_circle(RP, PLATFORM_DEG[i]);
            for k in 0..3 {
                assert!((r.base_joints_m()[i][k] - b[k]).abs() < 1e-12, "b{i}[{k}]");
                assert!(
                    (r.platform_joints_m()[i][k] - p[k]).abs() < 1e-12,
                    "p{i}[{k}]"
                );
            }
        }
    }

    #[test]
    fn pure_heave_matches_hand_computation() {
        let r = rig();
        for z in [-0.1, -0.03, 0.0, 0.07, 0.12] {
            let legs = r.inverse(&Pose {
                z_m: z,
                ..Pose::NEUTRAL
            });
            for i in 0..6 {
                let b = on_circle(RB, BASE_DEG[i]);
                let p = on_circle(RP, PLATFORM_DEG[i]);
                let (dx, dy, dz) = (p[0] - b[0], p[1] - b[1], H + z);
                let expect = (dx * dx + dy * dy + dz * dz).sqrt();
                assert!((legs[i] - expect).abs() < 1e-12, "z {z} leg {i}");
            }
        }
    }

    #[test]
    fn pure_yaw_matches_law_of_cosines() {
        // Yawing by ψ turns each platform joint to θ_P + ψ, so
        // L² = r_B² + r_P² − 2·r_B·r_P·cos(θ_P + ψ − θ_B) + h².
        let r = rig();
        for psi_deg in [-20.0f64, -5.0, 7.5, 18.0] {
            let legs = r.inverse(&Pose {
                yaw_rad: psi_deg.to_radians(),
                ..Pose::NEUTRAL
            });
            for i in 0..6 {
                let d = (PLATFORM_DEG[i] + psi_deg - BASE_DEG[i]).to_radians();
                let expect = (RB * RB + RP * RP - 2.0 * RB * RP * d.cos() + H * H).sqrt();
                assert!((legs[i] - expect).abs() < 1e-12, "yaw {psi_deg} leg {i}");
            }
            // Even legs lean clockwise (θ_P − θ_B = −35°): positive yaw
            // turns their platform end back over the base end and shortens
            // them, while the odd legs lengthen.
            assert!((legs[0] < legs[1]) == (psi_deg > 0.0));
        }
    }

    #[test]
    fn asymmetric_pose_component_by_component() {
        let r = rig();
        let pose = Pose {
            x_m: 0.04,
            y_m: -0.03,
            z_m: 0.02,
            roll_rad: 0.10,
            pitch_rad: -0.07,
            yaw_rad: 0.05,
        };
        // R = Rz·Ry·Rx written out by hand.
        let (sr, cr) = pose.roll_rad.sin_cos();
        let (sp, cp) = pose.pitch_rad.sin_cos();
        let (sy, cy) = pose.yaw_rad.sin_cos();
        let rm = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ];
        let origin = [pose.x_m, pose.y_m, H + pose.z_m];
        let legs = r.inverse(&pose);
        let jac = r.jacobian(&pose);
        for i in 0..6 {
            let b = on_circle(RB, BASE_DEG[i]);
            let p = on_circle(RP, PLATFORM_DEG[i]);
            let mut l = [0.0; 3];
            for row in 0..3 {
                let rp: f64 = (0..3).map(|c| rm[row][c] * p[c]).sum();
                l[row] = origin[row] + rp - b[row];
            }
            let len = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
            assert!((legs[i] - len).abs() < 1e-12, "leg {i}");
            // The Jacobian's first three entries are the unit leg vector.
            for k in 0..3 {
                assert!((jac[(i, k)] - l[k] / len).abs() < 1e-12, "n{i}[{k}]");
            }
        }
        // Not a symmetric pose: the six lengths really differ.
        let spread = legs.iter().cloned().fold(f64::MIN, f64::max)
            - legs.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread > 0.02, "spread {spread}");
    }

    #[test]
    fn non_finite_pose_gives_non_finite_legs() {
        let legs = rig().inverse(&Pose {
            pitch_rad: f64::NAN,
            ..Pose::NEUTRAL
        });
        assert!(legs.iter().any(|l| !l.is_finite()));
        assert!(rig()
            .condition_number(&Pose {
                x_m: f64::INFINITY,
                ..Pose::NEUTRAL
            })
            .is_nan());
    }

    #[test]
    fn neutral_is_well_conditioned() {
        let c = rig().condition_number(&Pose::NEUTRAL);
        assert!((1.0..10.0).contains(&c), "condition {c}");
        let default =
            StewartPlatform::new(&hexacue_common::config::kinematics::KinematicsConfig::default())
                .expect("default geometry");
        let c = default.condition_number(&Pose::NEUTRAL);
        assert!(c < 10.0, "default condition {c}");
    }

    #[test]
    fn neutral_jacobian_rows_are_unit_and_moment_is_perpendicular() {
        let jac = rig().jacobian(&Pose::NEUTRAL);
        for i in 0..6 {
            let n = Vector3::new(jac[(i, 0)], jac[(i, 1)], jac[(i, 2)]);
            let m = Vector3::new(jac[(i, 3)], jac[(i, 4)], jac[(i, 5)]);
            assert!((n.norm() - 1.0).abs() < 1e-12);
            assert!(n.dot(&m).abs() < 1e-12);
        }
        // The heave column is h/L₀ for every leg.
        let l0 = test_cfg().neutral_leg_length_m();
        for i in 0..6 {
            assert!((jac[(i, 2)] - H / l0).abs() < 1e-12);
        }
    }

    /// Pose after moving by `v·t` and rotating by `ω·t` (base frame).
    fn moved(pose: &Pose, twist: &[f64; 6], t: f64) -> Pose {
        let w = Vector3::new(twist[3], twist[4], twist[5]) * t;
        let rot = Rotation3::new(w) * pose.rotation();
        let (roll, pitch, yaw) = rot.euler_angles();
        Pose {
            x_m: pose.x_m + twist[0] * t,
            y_m: pose.y_m + twist[1] * t,
            z_m: pose.z_m + twist[2] * t,
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Each column k of J is ∂L/∂(twist_k): central differences of IK
        /// along a pure translation or a pure base-frame rotation.
        #[test]
        fn jacobian_matches_finite_differences(pose in pose_in_box()) {
            let r = rig();
            let jac = r.jacobian(&pose);
            let h = 1e-6;
            for k in 0..6 {
                let mut twist = [0.0; 6];
                twist[k] = 1.0;
                let plus = r.inverse(&moved(&pose, &twist, h));
                let minus = r.inverse(&moved(&pose, &twist, -h));
                for i in 0..6 {
                    let fd = (plus[i] - minus[i]) / (2.0 * h);
                    prop_assert!((jac[(i, k)] - fd).abs() < 1e-7,
                        "J[{},{}] = {} vs fd {}", i, k, jac[(i, k)], fd);
                }
            }
        }

        /// l̇ = J·[v; ω] along an arbitrary twist.
        #[test]
        fn jacobian_predicts_leg_rates(pose in pose_in_box(),
                                       tw in proptest::array::uniform6(-1.0..1.0f64)) {
            let r = rig();
            let rates = r.jacobian(&pose) * nalgebra::Vector6::from(tw);
            let h = 1e-6;
            let plus = r.inverse(&moved(&pose, &tw, h));
            let minus = r.inverse(&moved(&pose, &tw, -h));
            for i in 0..6 {
                prop_assert!((rates[i] - (plus[i] - minus[i]) / (2.0 * h)).abs() < 1e-7);
            }
        }

        /// Mirror symmetry about the x–z plane: y → −y maps the joint layout
        /// onto itself (base −γ_B ↔ +γ_B, 120° ↔ 240°), so the mirrored pose
        /// (x, −y, z, −roll, pitch, −yaw) has the same legs, permuted
        /// 0↔1, 2↔5, 3↔4.
        #[test]
        fn ik_has_mirror_symmetry(pose in pose_in_box()) {
            let r = rig();
            let legs = r.inverse(&pose);
            let mirrored = r.inverse(&Pose {
                y_m: -pose.y_m,
                roll_rad: -pose.roll_rad,
                yaw_rad: -pose.yaw_rad,
                ..pose
            });
            for (i, j) in [1, 0, 5, 4, 3, 2].into_iter().enumerate() {
                prop_assert!((legs[i] - mirrored[j]).abs() < 1e-12);
            }
        }

        /// Three-fold symmetry: conjugating the pose by Rz(120°)
        /// (p → Rz·p, R → Rz·R·Rzᵀ) maps leg i onto leg i + 2.
        #[test]
        fn ik_has_three_fold_symmetry(pose in pose_in_box()) {
            let r = rig();
            let legs = r.inverse(&pose);
            let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), 120f64.to_radians());
            let t = rz * Vector3::new(pose.x_m, pose.y_m, pose.z_m);
            let (roll, pitch, yaw) = (rz * pose.rotation() * rz.inverse()).euler_angles();
            let turned = r.inverse(&Pose {
                x_m: t.x, y_m: t.y, z_m: t.z,
                roll_rad: roll, pitch_rad: pitch, yaw_rad: yaw,
            });
            for i in 0..6 {
                prop_assert!((legs[i] - turned[(i + 2) % 6]).abs() < 1e-12);
            }
        }
    }
}
