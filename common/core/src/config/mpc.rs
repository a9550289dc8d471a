//! `[washout.mpc]`: model-predictive motion cueing (`washout.mode = "mpc"`).
//!
//! A condensed quadratic program over a horizon of `blocks × block_frames`
//! frames, the platform accelerations held per block (move blocking), the
//! leg lengths and rates linearized through the inverse-kinematics Jacobian
//! as constraints (docs/washout.md, "Model-predictive mode").

use serde::{Deserialize, Serialize};

use super::{check, check_all, check_range, ConfigError};

/// `[washout.mpc]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpcConfig {
    /// Blocks of the horizon (one acceleration per degree of freedom each).
    pub blocks: u32,
    /// Frames per block; the horizon is `blocks × block_frames` frames.
    pub block_frames: u32,
    /// Weight on the perceived error (through the otolith and canal models)
    /// per channel: specific force x, y, z (per (m/s²)²), angular rate roll,
    /// pitch, yaw (per (rad/s)²).
    pub perceived_weight: [f64; 6],
    /// Weight pulling each degree of freedom back to neutral: x, y, z (per
    /// m²), roll, pitch, yaw (per rad²).
    pub position_weight: [f64; 6],
    /// Weight on the platform's velocity per degree of freedom (per (m/s)²,
    /// (rad/s)²).
    pub velocity_weight: [f64; 6],
    /// Weight on the platform acceleration (per (m/s²)², (rad/s²)²).
    pub acceleration_weight: f64,
    /// Weight on the change of acceleration from one block to the next and
    /// from the last frame's to the first block's.
    pub acceleration_change_weight: f64,
    /// Share of the workspace stage's leg limits (length room from neutral,
    /// velocity, acceleration, jerk) the plan may use, so that the
    /// linearization error stays inside them.
    pub limit_fraction: f64,
    /// Most ADMM iterations per frame (a solve that has not converged by
    /// then gives the frame the classical output).
    pub max_iterations: u32,
    /// Wall-clock budget of a solve in the washout process, ms (over it the
    /// frame gets the classical output). `hexacue sim` does not apply it, so
    /// that its output is deterministic.
    pub budget_ms: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            // 10 blocks of 0.1 s: a 1 s horizon (Dagdelen et al. 2009 use
            // horizons of the order of a second).
            blocks: 10,
            block_frames: 5,
            // The rates weighted 4× the specific force: the fitness sums
            // RMS (not squares), and the rates' errors are the smaller.
            perceived_weight: [1.0, 1.0, 1.0, 4.0, 4.0, 4.0],
            position_weight: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            velocity_weight: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
            acceleration_weight: 1e-3,
            acceleration_change_weight: 1e-2,
            limit_fraction: 0.9,
            max_iterations: 150,
            budget_ms: 4.0,
        }
    }
}

impl MpcConfig {
    /// Check every value against what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = "washout.mpc";
        check(
            &format!("{p}.blocks"),
            self.blocks,
            (2..=20).contains(&self.blocks),
            "an integer from 2 to 20",
        )?;
        check(
            &format!("{p}.block_frames"),
            self.block_frames,
            (1..=25).contains(&self.block_frames),
            "an integer from 1 to 25",
        )?;
        let frames = self.blocks * self.block_frames;
        check(
            &format!("{p}.blocks × {p}.block_frames"),
            frames,
            frames <= 150,
            "at most 150 frames (a 3 s horizon)",
        )?;
        check_all(
            &format!("{p}.perceived_weight"),
            &self.perceived_weight,
            0.0,
            1e6,
        )?;
        check_all(
            &format!("{p}.position_weight"),
            &self.position_weight,
            0.0,
            1e6,
        )?;
        check_all(
            &format!("{p}.velocity_weight"),
            &self.velocity_weight,
            0.0,
            1e6,
        )?;
        check_range(
            &format!("{p}.acceleration_weight"),
            self.acceleration_weight,
            1e-9,
            1e6,
        )?;
        check_range(
            &format!("{p}.acceleration_change_weight"),
            self.acceleration_change_weight,
            0.0,
            1e6,
        )?;
        check_range(
            &format!("{p}.limit_fraction"),
            self.limit_fraction,
            0.1,
            1.0,
        )?;
        check(
            &format!("{p}.max_iterations"),
            self.max_iterations,
            (10..=100_000).contains(&self.max_iterations),
            "an integer from 10 to 100000",
        )?;
        check_range(&format!("{p}.budget_ms"), self.budget_ms, 0.1, 20.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_valid_and_bad_values_are_named() {
        MpcConfig::default().validate().expect("default");
        let bad = MpcConfig {
            blocks: 1,
            ..MpcConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("washout.mpc.blocks"), "{e}");
        let bad = MpcConfig {
            blocks: 20,
            block_frames: 25,
            ..MpcConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("150 frames"), "{e}");
        let bad = MpcConfig {
            limit_fraction: 1.5,
            ..MpcConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("washout.mpc.limit_fraction"), "{e}");
        let bad = MpcConfig {
            position_weight: [1.0, f64::NAN, 1.0, 1.0, 1.0, 1.0],
            ..MpcConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("washout.mpc.position_weight[1]"), "{e}");
    }
}
