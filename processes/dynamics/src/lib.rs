//! hexacue bicycle dynamics: the rider's steering, pedalling and braking in,
//! the motion at the rider's head out, one 20 ms frame at a time.
//!
//! The model (equations, frames, defaults and their sources in
//! `docs/dynamics.md`):
//! - longitudinal: pedal force (rear-wheel torque / wheel radius), rolling
//!   resistance, aerodynamic drag, brake and grade; the speed never goes
//!   below zero and at rest the holding forces never push backwards;
//! - lateral/yaw: the linear single-track model with tyre cornering
//!   stiffness (smoothly friction-limited), blended into the kinematic model
//!   r = u·tan δ / L between 1 and 2 m/s so nothing divides by the speed;
//! - lean: the rider balances, tracking φ_ss = −atan(u·r/g) (ISO roll: a left
//!   lean is negative) through second-order dynamics;
//! - terrain: a configured road profile (grade points, raised-cosine bumps,
//!   an undulation) gives pitch and bounce; the default is level ground;
//! - output: specific force f = a − g and angular velocity at the head, in
//!   the road frame (yaw + pitch, no lean) by default, attitude with the lean.
//!
//! Integration is classical RK4 in as many equal substeps per frame as the
//! stiffness of the tyre modes at the current speed needs (one while
//! cruising, a few just above the low-speed blend); [`Bicycle::step`] is
//! deterministic and never allocates.
//!
//! ```
//! use hexacue_common::config::dynamics::DynamicsConfig;
//! use hexacue_common::wire::DriverInput;
//! use hexacue_dynamics::Bicycle;
//!
//! let mut bike = Bicycle::new(&DynamicsConfig::default()).expect("valid default");
//! let at_rest = bike.motion();
//! assert!((at_rest.specific_force_mps2[2] - 9.80665).abs() < 1e-12);
//! let push = DriverInput { steer_rad: 0.0, pedal_torque_nm: 30.0, brake: 0.0 };
//! for _ in 0..50 {
//!     bike.step(&push, 0.02);
//! }
//! assert!(bike.state().speed_mps > 0.5);
//! ```

mod bicycle;
mod error;
mod fall;
mod integrate;
mod model;
mod near;
pub mod node;
mod output;
mod rider;
mod state;
mod terrain;
mod tyres;

pub use bicycle::{Bicycle, InputFaults, MAX_DT_S, SLIDING_GRIP_USE};
pub use error::DynamicsError;
pub use fall::{REST_MPS, REST_RAD_S};
pub use model::Phase as RidePhase;
pub use state::{BicycleState, EnergyAccount, RideStatus};
