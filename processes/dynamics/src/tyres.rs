//! Tyre forces within each tyre's friction circle.
//!
//! Each tyre transmits at most μ·N (N its static load). The longitudinal
//! force comes first — the rear tyre carries the drive minus its share of
//! the brake, the front its share of the brake — and the lateral force gets
//! what the circle leaves:
//!
//! ```text
//! rear:  Y_r = √((μN_r)² − F_xr²)                 (F_xr ⟂ F_yr)
//! front: Y_f = √((μN_f)² − B_f²) − B_f·|sin δ|     (B_f along the heading,
//!                                                  F_yf ⟂ the front wheel)
//! F_y = Y·tanh(C·α / Y)
//! ```
//!
//! so |F_x + F_y| ≤ μN on each tyre (for the front, with the brake force
//! along the heading and the lateral force at δ to it, the `− B_f·|sin δ|`
//! term keeps the vector sum inside the circle). The tanh keeps the
//! cornering stiffness C at small slip and saturates smoothly at the
//! capacity.
//!
//! The slip angles are minus the lateral slip velocity of each contact,
//! in its wheel's frame, over the horizontal speed u — referred to at least
//! u_ref (`low_speed.slip_reference_mps`), so that nothing divides by zero
//! at standstill:
//!
//! ```text
//! α_f = (u·sin δ − (v + l_f·r)·cos δ) / max(u, u_ref)    α_r = (l_r·r − v) / max(u, u_ref)
//! ```
//!
//! (≈ δ − (v + l_f·r)/u for small δ above u_ref). Since F_y has the sign of
//! α, the power of each lateral force, F_y·v_lat = −F_y·α·max(u, u_ref), is
//! never positive: the tyres only dissipate (the energy balance of the
//! model, docs/dynamics.md).

use crate::near::Anchors;

/// Smallest lateral capacity used as a divisor, N (a tyre using all its
/// grip longitudinally has no lateral force left).
const MIN_CAPACITY_N: f64 = 1e-9;

/// Loads and longitudinal forces of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreInput {
    /// Horizontal speed u_h ≥ 0, m/s.
    pub u_h: f64,
    /// Speed the slip angles are referred to, max(u_h, u_ref) > 0, m/s.
    pub u_slip: f64,
    /// Tyre-model lateral velocity and yaw rate.
    pub v: f64,
    /// Yaw rate, rad/s.
    pub r: f64,
    /// μ·N of the front and rear tyre, N.
    pub grip_f: f64,
    /// μ·N of the rear tyre, N.
    pub grip_r: f64,
    /// Longitudinal force on the front tyre (its brake share, ≥ 0, opposing), N.
    pub brake_f: f64,
    /// Longitudinal force on the rear tyre (drive − brake share), N.
    pub fx_r: f64,
}

/// Lateral forces and what they do.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TyreForces {
    /// Front lateral force, perpendicular to the front wheel, N.
    pub fy_f: f64,
    /// Rear lateral force, N.
    pub fy_r: f64,
    /// Power dissipated by lateral slip, −Σ F_y·v_lat ≥ 0, W.
    pub slip_power_w: f64,
    /// Largest share of its friction circle a tyre uses, squared (0 … 1).
    pub grip_use2: f64,
}

/// Geometry and stiffness of the two tyres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyres {
    /// Front and rear cornering stiffness, N/rad.
    pub c_f: f64,
    /// Rear cornering stiffness, N/rad.
    pub c_r: f64,
    /// CG to front contact, m.
    pub l_f: f64,
    /// CG to rear contact, m.
    pub l_r: f64,
}

impl Tyres {
    /// The lateral forces at steer (sin δ, cos δ).
    #[inline(always)]
    pub fn forces(&self, t: &TyreInput, sin_d: f64, cos_d: f64, an: &mut Anchors) -> TyreForces {
        let inv_u = 1.0 / t.u_slip;
        let alpha_f = (t.u_h * sin_d - (t.v + self.l_f * t.r) * cos_d) * inv_u;
        let alpha_r = (self.l_r * t.r - t.v) * inv_u;
        let y_r = (t.grip_r * t.grip_r - t.fx_r * t.fx_r).max(0.0).sqrt();
        let y_f = ((t.grip_f * t.grip_f - t.brake_f * t.brake_f)
            .max(0.0)
            .sqrt()
            - t.brake_f * sin_d.abs())
        .max(0.0);
        let fy_f = if y_f > MIN_CAPACITY_N {
            y_f * an.tanh_front(self.c_f * alpha_f / y_f)
        } else {
            0.0
        };
        let fy_r = if y_r > MIN_CAPACITY_N {
            y_r * an.tanh_rear(self.c_r * alpha_r / y_r)
        } else {
            0.0
        };
        let use_f = (fy_f * fy_f + t.brake_f * t.brake_f) / (t.grip_f * t.grip_f);
        let use_r = (fy_r * fy_r + t.fx_r * t.fx_r) / (t.grip_r * t.grip_r);
        TyreForces {
            fy_f,
            fy_r,
            slip_power_w: t.u_slip * (fy_f * alpha_f + fy_r * alpha_r),
            grip_use2: use_f.max(use_r),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const TYRES: Tyres = Tyres {
        c_f: 4000.0,
        c_r: 8000.0,
        l_f: 0.68,
        l_r: 0.34,
    };

    proptest! {
        /// Whatever the slip, drive and brake: each tyre stays inside its
        /// friction circle and the lateral forces never do positive work.
        #[test]
        fn forces_stay_in_the_circle_and_dissipate(
            u in 0.0f64..30.0, v in -20.0f64..20.0, r in -5.0f64..5.0,
            delta in -1.2f64..1.2, brake in 0.0f64..1.0, drive in 0.0f64..1.0,
        ) {
            let (grip_f, grip_r) = (222.0, 445.0);
            let brake_f = brake * grip_f;
            let fx_r = drive * grip_r - brake * grip_r;
            let t = TyreInput { u_h: u, u_slip: u.max(2.0), v, r, grip_f, grip_r, brake_f, fx_r };
            let (s, c) = delta.sin_cos();
            let f = TYRES.forces(&t, s, c, &mut Anchors::default());
            // Front: brake along the heading, lateral force at δ to it.
            let front = ((-brake_f - f.fy_f * s).powi(2) + (f.fy_f * c).powi(2)).sqrt();
            let rear = (fx_r * fx_r + f.fy_r * f.fy_r).sqrt();
            prop_assert!(front <= grip_f * (1.0 + 1e-12), "front {front}");
            prop_assert!(rear <= grip_r * (1.0 + 1e-12), "rear {rear}");
            prop_assert!(f.slip_power_w >= 0.0, "slip power {}", f.slip_power_w);
            // The same from the contact velocities.
            let v_lat_f = -u * s + (v + TYRES.l_f * r) * c;
            let v_lat_r = v - TYRES.l_r * r;
            let p = -(f.fy_f * v_lat_f + f.fy_r * v_lat_r);
            prop_assert!((p - f.slip_power_w).abs() <= 1e-9 * (1.0 + p.abs()), "{p}");
            prop_assert!(f.grip_use2 <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn small_slip_has_the_cornering_stiffness() {
        let t = TyreInput {
            u_h: 10.0,
            u_slip: 10.0,
            v: 0.0,
            r: 0.0,
            grip_f: 222.0,
            grip_r: 445.0,
            brake_f: 0.0,
            fx_r: 0.0,
        };
        let d: f64 = 1e-5;
        let f = TYRES.forces(&t, d.sin(), d.cos(), &mut Anchors::default());
        assert!((f.fy_f / d - TYRES.c_f).abs() < 1e-3 * TYRES.c_f);
        assert_eq!(f.fy_r, 0.0);
    }
}
