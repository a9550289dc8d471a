//! Errors of the servo emulator's setup calls (the per-substep physics never
//! fails: faults are drive states, see [`crate::DriveFault`]).

use hexacue_common::config::ConfigError;

/// What went wrong building or powering up the drives.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoError {
    /// A `[servo]` value is not allowed (the error names the key).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The frame period passed to the constructor is not usable.
    #[error("frame period {frame_s} s is not allowed: a number from 1 ms to 1 s")]
    FramePeriod {
        /// The rejected period, s.
        frame_s: f64,
    },
    /// A leg length handed to `power_up` lies outside the hard stops.
    #[error("axis {axis}: initial leg length {leg_m} m is outside the stroke {min_m}..{max_m} m")]
    InitialLeg {
        /// Axis index 0..6.
        axis: usize,
        /// The rejected length, m.
        leg_m: f64,
        /// Shortest mechanically possible length, m.
        min_m: f64,
        /// Longest mechanically possible length, m.
        max_m: f64,
    },
    /// Forward kinematics of the actual legs failed.
    #[error("forward kinematics of the actual legs failed: {0}")]
    Kinematics(#[from] hexacue_kinematics::KinematicsError),
    /// The Jacobian is singular at the actual pose.
    #[error("the Stewart Jacobian is singular at the actual pose")]
    Singular,
    /// An axis did not reach *operation enabled* during `power_up`.
    #[error("axis {axis} did not enable: state {state}, fault code {fault_code:#06x}")]
    EnableFailed {
        /// Axis index 0..6.
        axis: usize,
        /// The state it ended in.
        state: &'static str,
        /// Its fault code (0 = none).
        fault_code: u16,
    },
}
