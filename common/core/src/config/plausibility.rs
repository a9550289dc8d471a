//! `[plausibility]` section: what vehicle motion is physically plausible.
//! Motion outside these bounds (or not finite) is refused where it enters
//! the stack — a scenario file with its file:line:column, a live source
//! counted and replaced by its last good frame — and the washout saturates
//! what it is given to them (see [`crate::plausibility`]).

use serde::{Deserialize, Serialize};

use super::{check_range, ConfigError};

/// `[plausibility]` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlausibilityConfig {
    /// Largest plausible |f| (specific force, gravity included), m/s².
    pub max_specific_force_mps2: f64,
    /// Largest plausible |ω| (angular velocity), rad/s.
    pub max_angular_rate_rad_s: f64,
}

impl Default for PlausibilityConfig {
    fn default() -> Self {
        PlausibilityConfig {
            // ≈ 5 g: far above what a bicycle (friction-limited, ≈ 1 g
            // horizontal) or a road car gives, below what only a crash or a
            // broken sensor does.
            max_specific_force_mps2: 50.0,
            // ≈ 570 deg/s: a bicycle's yaw rate stays below ≈ 2 rad/s, a
            // spinning car below ≈ 5 rad/s.
            max_angular_rate_rad_s: 10.0,
        }
    }
}

impl PlausibilityConfig {
    /// Check every value against what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // Above 1 g, or a vehicle at rest would be implausible.
        check_range(
            "plausibility.max_specific_force_mps2",
            self.max_specific_force_mps2,
            15.0,
            1000.0,
        )?;
        check_range(
            "plausibility.max_angular_rate_rad_s",
            self.max_angular_rate_rad_s,
            0.5,
            100.0,
        )
    }
}
