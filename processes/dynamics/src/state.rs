//! The bicycle's state as users see it, and its mapping to the integrated
//! vector; the ride status and the energy accounts.

use crate::model::{ix, Phase, Vector};

/// State of the bicycle. Integrated fields are x, y, heading, speed, lean,
/// lean rate, distance and the tyre model's lateral velocity and yaw rate;
/// pitch, pitch rate and bounce follow from the road under the wheels. In
/// [`crate::Bicycle::set_state`] the derived fields are recomputed and the
/// given lateral velocity and yaw rate become the tyre model's (the bicycle's
/// own above `low_speed.dynamic_above_mps`; below, the kinematic values
/// take over progressively).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BicycleState {
    /// World position [x, y] of the reference point (on the ground below the
    /// centre of mass), m.
    pub position_m: [f64; 2],
    /// Heading ψ (ISO yaw, nose left positive), rad.
    pub heading_rad: f64,
    /// Speed along the road u (≥ 0), m/s.
    pub speed_mps: f64,
    /// Lateral velocity v of the reference point in the heading frame (left
    /// positive), m/s. Blended with the kinematic value below
    /// `low_speed.dynamic_above_mps` (see `docs/dynamics.md`).
    pub lateral_velocity_mps: f64,
    /// Yaw rate r = ψ̇ (left turn positive), rad/s. Blended like the lateral velocity.
    pub yaw_rate_rad_s: f64,
    /// Lean φ (ISO roll: right side down positive, so a left lean is negative), rad.
    pub lean_rad: f64,
    /// Lean rate φ̇, rad/s.
    pub lean_rate_rad_s: f64,
    /// Pitch θ (ISO: nose down positive, so uphill is negative), rad. Derived.
    pub pitch_rad: f64,
    /// Pitch rate θ̇, rad/s. Derived.
    pub pitch_rate_rad_s: f64,
    /// Height z of the reference point (road height under it), m. Derived.
    pub bounce_m: f64,
    /// Horizontal distance travelled s (the road-profile coordinate), m.
    pub distance_m: f64,
    /// Handlebar (front-wheel) angle in use, after the rider's lag and rate
    /// limit (positive left), rad.
    pub steer_rad: f64,
    /// The rider's anaerobic work capacity W′ spent, J (0 = fresh).
    pub anaerobic_used_j: f64,
}

impl BicycleState {
    /// The integrated vector; non-finite fields become 0 and a negative speed
    /// becomes 0. Returns the vector, the number of non-finite fields and
    /// whether the speed was negative.
    pub(crate) fn to_vector(self) -> (Vector, u64, bool) {
        let raw = [
            self.position_m[0],
            self.position_m[1],
            self.heading_rad,
            self.speed_mps,
            self.lateral_velocity_mps,
            self.yaw_rate_rad_s,
            self.lean_rad,
            self.lean_rate_rad_s,
            self.distance_m,
        ];
        let mut non_finite = 0;
        let mut x = Vector::zeros();
        for (i, v) in raw.iter().enumerate() {
            if v.is_finite() {
                x[i] = *v;
            } else {
                non_finite += 1;
            }
        }
        let negative = x[ix::U] < 0.0;
        if negative {
            x[ix::U] = 0.0;
        }
        (x, non_finite, negative)
    }

    /// From the integrated vector and the derived quantities.
    pub(crate) fn from_vector(x: &Vector, d: Derived) -> Self {
        BicycleState {
            position_m: [x[ix::X], x[ix::Y]],
            heading_rad: x[ix::PSI],
            speed_mps: x[ix::U],
            lateral_velocity_mps: d.lateral_velocity_mps,
            yaw_rate_rad_s: d.yaw_rate_rad_s,
            lean_rad: x[ix::PHI],
            lean_rate_rad_s: x[ix::PHI_DOT],
            pitch_rad: d.pitch_rad,
            pitch_rate_rad_s: d.pitch_rate_rad_s,
            bounce_m: d.bounce_m,
            distance_m: x[ix::S],
            steer_rad: d.steer_rad,
            anaerobic_used_j: d.anaerobic_used_j,
        }
    }
}

/// State fields that are not integrated directly.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Derived {
    pub(crate) pitch_rad: f64,
    pub(crate) pitch_rate_rad_s: f64,
    pub(crate) bounce_m: f64,
    pub(crate) lateral_velocity_mps: f64,
    pub(crate) yaw_rate_rad_s: f64,
    pub(crate) steer_rad: f64,
    pub(crate) anaerobic_used_j: f64,
}

/// What the rider is doing at the end of the last frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RideStatus {
    /// Riding, fallen (sliding to a stop after a capsize) or down (at rest
    /// after a fall, until the rider rides on).
    pub phase: Phase,
    /// Capsizes since construction (kept by `reset`).
    pub falls: u64,
    /// Handlebar angle in use, rad.
    pub steer_rad: f64,
    /// Drive force delivered at the rear contact, N (the request, capped by
    /// the power available over the speed and by the rear tyre's grip).
    pub drive_force_n: f64,
    /// Mean drive power over the last frame, W.
    pub rider_power_w: f64,
    /// Power the rider can give now, W (peak … sustained, by W′ spent).
    pub available_power_w: f64,
    /// Largest share of its friction circle a tyre uses, 0 … 1.
    pub grip_use: f64,
    /// A tyre is at its friction limit ([`crate::SLIDING_GRIP_USE`] or more).
    pub sliding: bool,
    /// Time the lean has been held at its limit, s (a capsize at
    /// `fall.capsize_time_s`).
    pub lean_at_limit_s: f64,
    /// Specific force at the reference point below the centre of mass,
    /// road frame, m/s²: what the tyres and the air push with, over the
    /// mass (the head's [`hexacue_common::wire::VehicleMotion`] adds the
    /// rigid-body terms of lean and yaw).
    pub reference_force_mps2: [f64; 3],
}

/// Energy accounts, J, integrated with the motion (RK4, same stages).
/// With the kinetic energy K = ½m(u² + v²) + ½I_z(φ)·r²:
/// ΔK = rider + gravity + lean − drag − rolling_brake − tyre_slip − fall,
/// up to RK4's error and the speed's clamp at 0 (docs/dynamics.md).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyAccount {
    /// Work of the drive force, J.
    pub rider_j: f64,
    /// Work of gravity along the road (positive downhill), J.
    pub gravity_j: f64,
    /// Lost to aerodynamic drag, J.
    pub drag_j: f64,
    /// Lost to rolling resistance and the brakes, J.
    pub rolling_brake_j: f64,
    /// Lost to lateral tyre slip, J.
    pub tyre_slip_j: f64,
    /// Lost by the fallen bicycle sliding to a stop, J.
    pub fall_j: f64,
    /// Put into the yaw motion by the lean changing the yaw inertia
    /// (½·I_z'(φ)·φ̇·r²: the rider's balancing; either sign), J.
    pub lean_j: f64,
}

impl EnergyAccount {
    pub(crate) fn from_vector(x: &Vector) -> Self {
        EnergyAccount {
            rider_j: x[ix::E_RIDER],
            gravity_j: x[ix::E_GRAVITY],
            drag_j: x[ix::E_DRAG],
            rolling_brake_j: x[ix::E_HOLD],
            tyre_slip_j: x[ix::E_SLIP],
            fall_j: x[ix::E_FALL],
            lean_j: x[ix::E_LEAN],
        }
    }

    /// Energy in minus energy lost, J: the kinetic energy change it predicts.
    pub fn net_j(&self) -> f64 {
        self.rider_j + self.gravity_j + self.lean_j
            - self.drag_j
            - self.rolling_brake_j
            - self.tyre_slip_j
            - self.fall_j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_sanitize() {
        let s = BicycleState {
            position_m: [1.0, 2.0],
            heading_rad: 0.3,
            speed_mps: 5.0,
            lateral_velocity_mps: 0.1,
            yaw_rate_rad_s: 0.2,
            lean_rad: -0.1,
            lean_rate_rad_s: 0.05,
            distance_m: 12.0,
            ..BicycleState::default()
        };
        let (x, nf, neg) = s.to_vector();
        assert!(nf == 0 && !neg);
        let d = Derived {
            lateral_velocity_mps: x[ix::V],
            yaw_rate_rad_s: x[ix::R],
            ..Derived::default()
        };
        let s = BicycleState {
            steer_rad: 0.0,
            anaerobic_used_j: 0.0,
            ..s
        };
        assert_eq!(BicycleState::from_vector(&x, d), s);

        let bad = BicycleState {
            speed_mps: -1.0,
            lean_rad: f64::NAN,
            ..s
        };
        let (x, nf, neg) = bad.to_vector();
        assert!(nf == 1 && neg);
        assert_eq!(x[ix::U], 0.0);
        assert_eq!(x[ix::PHI], 0.0);
    }
}
