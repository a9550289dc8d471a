//! Classical washout with fuzzy real-time tuning (Song, Jung & Ko, §4–§5).
//!
//! [`Washout::step`] takes the vehicle's specific force and angular velocity
//! every 20 ms frame and returns the commanded platform pose:
//!
//! - **translation**: `K·(f − (0, 0, g))` through the high-pass
//!   `s²/(s²+2ζωs+ω²)` (optionally times the return filter `s/(s+ω_b)`,
//!   `order = 3`) and double integration, realised with the platform
//!   position and velocity as states;
//! - **tilt coordination**: `K·f_x`, `K·f_y` through the low-pass
//!   `ω²/(s²+2ζωs+ω²)`, then `pitch = −asin(f_Lx/g)`, `roll = asin(f_Ly/g)`
//!   (argument clamped to ±sin(max tilt)), rate-limited after the asin;
//! - **rotation**: the angular rate through `s/(s+ω)`, integrated;
//!   `roll/pitch = high-passed angle + tilt`, `yaw = high-passed angle`.
//!
//! Every filter is discretized exactly (first-order hold) each frame at the
//! current cutoff, so the fuzzy tuner can change cutoffs every frame without
//! jumps. In `fuzzy` mode the tuner reads the normalised workspace margins
//! DL/AL of the last commanded pose (closed-form leg-limit distances on the
//! [`StewartPlatform`](hexacue_kinematics::StewartPlatform)) and the
//! low-frequency specific force LFSF, and sets ω_HPFD, ω_LPFD, ω_HPFθ, K and
//! the tilt-rate limit by the configured rules (default: Table 1 of the
//! paper). Details and measured figures: `docs/washout.md`.
//!
//! ```
//! use hexacue_common::config::{kinematics::KinematicsConfig, washout::WashoutConfig};
//! use hexacue_common::constants::{FRAME_PERIOD_S, GRAVITY_MPS2};
//! use hexacue_kinematics::StewartPlatform;
//! use hexacue_washout::Washout;
//!
//! let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("default rig");
//! let mut washout = Washout::new(&WashoutConfig::default(), rig, FRAME_PERIOD_S).expect("default config");
//! // Accelerating forward at 1 m/s²: the platform surges forward, pitches nose-up.
//! let mut out = washout.step(&[1.0, 0.0, GRAVITY_MPS2], &[0.0; 3]);
//! for _ in 0..25 {
//!     out = washout.step(&[1.0, 0.0, GRAVITY_MPS2], &[0.0; 3]);
//! }
//! assert!(out.pose.x_m > 0.0 && out.pose.pitch_rad < 0.0);
//! ```

// Per-axis code indexes several parallel arrays (`gain[i]`, `state[i]`,
// `out[i]`) by axis; an index says that more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

mod crossings;
mod discretize;
mod error;
mod euler;
mod filters;
mod fuzzy;
mod leg_limits;
mod margins;
mod mpc;
pub mod node;
pub mod qp;
mod washout;
mod workspace;

pub use error::WashoutError;
pub use hexacue_common::config::washout::{WashoutConfig, WashoutMode};
pub use mpc::MpcStats;
pub use washout::{Tuning, Washout, WashoutOutput};
pub use workspace::WorkspaceReport;
