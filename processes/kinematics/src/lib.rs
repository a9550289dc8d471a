//! Stewart–Gough (6-6) platform kinematics for hexacue.
//!
//! [`StewartPlatform`] holds the joint layout built from a
//! [`KinematicsConfig`](hexacue_common::config::kinematics::KinematicsConfig)
//! and offers inverse kinematics (pose → six joint-to-joint leg lengths), the
//! inverse-kinematics Jacobian, damped Newton–Raphson forward kinematics with
//! a warm start, and workspace queries against the leg-length limits
//! (reachability, distance to the boundary along a direction, single-axis
//! limits). Everything per frame works on fixed arrays and nalgebra stack
//! types: nothing allocates.
//!
//! Pose convention ([`Pose`](hexacue_common::Pose)): translation relative to
//! the neutral pose, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`; leg vector
//! `l_i = p + R·p_i − b_i` with `p = (x, y, neutral_height + z)`.
//!
//! ```
//! use hexacue_common::{config::kinematics::KinematicsConfig, Pose};
//! use hexacue_kinematics::StewartPlatform;
//!
//! let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("default geometry");
//! let pose = Pose { z_m: 0.05, roll_rad: 0.1, ..Pose::NEUTRAL };
//! let legs = rig.inverse(&pose);
//! assert!(rig.legs_within_limits(&legs));
//! let back = rig.forward(&legs, &Pose::NEUTRAL).expect("converges");
//! assert!((back.roll_rad - 0.1).abs() < 1e-9);
//! ```

mod error;
mod forward;
mod geometry;
mod inverse;
pub mod node;
pub mod supervisor;
#[cfg(test)]
mod test_support;
mod workspace;

pub use error::KinematicsError;
pub use geometry::StewartPlatform;
pub use workspace::AxisLimits;
