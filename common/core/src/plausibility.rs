//! Physically plausible vehicle motion: the check at the boundary where
//! motion enters the stack ([`check`]), the guard of a live source
//! ([`MotionGuard`]: counts an implausible frame and repeats the last good
//! one) and saturation ([`saturate`], what the washout does to whatever it
//! is given). Bounds: [`PlausibilityConfig`].

use crate::config::plausibility::PlausibilityConfig;
use crate::constants::GRAVITY_MPS2;
use crate::wire::VehicleMotion;

/// Why a vehicle-motion sample is implausible.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Implausible {
    /// A component is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// A magnitude is above its bound.
    #[error("|{what}| = {value:.4} is above the plausible {limit} (plausibility.{key})")]
    TooLarge {
        /// Which quantity.
        what: &'static str,
        /// Its magnitude.
        value: f64,
        /// The bound.
        limit: f64,
        /// The config key of the bound.
        key: &'static str,
    },
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `Ok` when the specific force and the angular velocity are finite and
/// within `bounds`.
pub fn check_vectors(
    specific_force_mps2: &[f64; 3],
    angular_velocity_rad_s: &[f64; 3],
    bounds: &PlausibilityConfig,
) -> Result<(), Implausible> {
    for (what, v) in [
        ("specific force", specific_force_mps2),
        ("angular velocity", angular_velocity_rad_s),
    ] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Implausible::NotFinite { what });
        }
    }
    let f = norm(specific_force_mps2);
    if f > bounds.max_specific_force_mps2 {
        return Err(Implausible::TooLarge {
            what: "specific force",
            value: f,
            limit: bounds.max_specific_force_mps2,
            key: "max_specific_force_mps2",
        });
    }
    let w = norm(angular_velocity_rad_s);
    if w > bounds.max_angular_rate_rad_s {
        return Err(Implausible::TooLarge {
            what: "angular velocity",
            value: w,
            limit: bounds.max_angular_rate_rad_s,
            key: "max_angular_rate_rad_s",
        });
    }
    Ok(())
}

/// [`check_vectors`] on a whole sample (the other fields must be finite too).
pub fn check(m: &VehicleMotion, bounds: &PlausibilityConfig) -> Result<(), Implausible> {
    check_vectors(&m.specific_force_mps2, &m.angular_velocity_rad_s, bounds)?;
    let rest = m.position_m.iter().chain(&m.attitude_rad);
    if rest.chain([&m.speed_mps]).any(|x| !x.is_finite()) {
        return Err(Implausible::NotFinite {
            what: "position, attitude or speed",
        });
    }
    Ok(())
}

/// Saturate in place: a non-finite specific force becomes rest
/// (0, 0, +g), a non-finite angular velocity zero; a vector longer than its
/// bound is scaled back onto it (direction kept).
pub fn saturate(
    specific_force_mps2: &mut [f64; 3],
    angular_velocity_rad_s: &mut [f64; 3],
    bounds: &PlausibilityConfig,
) {
    if specific_force_mps2.iter().any(|x| !x.is_finite()) {
        *specific_force_mps2 = [0.0, 0.0, GRAVITY_MPS2];
    }
    if angular_velocity_rad_s.iter().any(|x| !x.is_finite()) {
        *angular_velocity_rad_s = [0.0; 3];
    }
    for (v, max) in [
        (specific_force_mps2, bounds.max_specific_force_mps2),
        (angular_velocity_rad_s, bounds.max_angular_rate_rad_s),
    ] {
        let n = norm(v);
        if n > max {
            let k = max / n;
            v.iter_mut().for_each(|x| *x *= k);
        }
    }
}

/// The guard of a live vehicle-motion source: a plausible frame passes and
/// becomes the last good one; an implausible one is counted and replaced by
/// the last good frame (rest before the first).
#[derive(Debug, Clone)]
pub struct MotionGuard {
    bounds: PlausibilityConfig,
    last_good: VehicleMotion,
    rejected: u64,
    last_error: Option<Implausible>,
}

impl MotionGuard {
    /// A guard with `bounds`; the last good frame starts at rest.
    pub fn new(bounds: PlausibilityConfig) -> MotionGuard {
        MotionGuard {
            bounds,
            last_good: VehicleMotion {
                specific_force_mps2: [0.0, 0.0, GRAVITY_MPS2],
                ..VehicleMotion::default()
            },
            rejected: 0,
            last_error: None,
        }
    }

    /// The frame to use for `m`: `m` itself when plausible, else the last
    /// good frame (and the rejection is counted).
    pub fn admit(&mut self, m: &VehicleMotion) -> VehicleMotion {
        match check(m, &self.bounds) {
            Ok(()) => {
                self.last_good = *m;
                *m
            }
            Err(e) => {
                self.rejected += 1;
                self.last_error = Some(e);
                self.last_good
            }
        }
    }

    /// Frames rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Why the newest rejected frame was rejected.
    pub fn last_error(&self) -> Option<Implausible> {
        self.last_error
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(f: [f64; 3], w: [f64; 3]) -> VehicleMotion {
        VehicleMotion {
            specific_force_mps2: f,
            angular_velocity_rad_s: w,
            ..VehicleMotion::default()
        }
    }

    #[test]
    fn bounds_and_non_finite_values_are_refused_with_their_key() {
        let b = PlausibilityConfig::default();
        assert!(check(&motion([1.0, 2.0, 9.81], [0.1, 0.0, 1.5]), &b).is_ok());
        let e = check(&motion([1e9, 0.0, 9.81], [0.0; 3]), &b).expect_err("too large");
        assert!(
            e.to_string()
                .contains("plausibility.max_specific_force_mps2"),
            "{e}"
        );
        let e = check(&motion([0.0, 0.0, 9.81], [0.0, 0.0, 11.0]), &b).expect_err("spin");
        assert!(e.to_string().contains("max_angular_rate_rad_s"), "{e}");
        let e = check(&motion([f64::NAN, 0.0, 9.81], [0.0; 3]), &b).expect_err("nan");
        assert!(matches!(e, Implausible::NotFinite { .. }), "{e}");
    }

    #[test]
    fn the_guard_repeats_the_last_good_frame_and_counts() {
        let mut g = MotionGuard::new(PlausibilityConfig::default());
        let good = motion([1.0, 0.0, 9.81], [0.0, 0.0, 0.5]);
        assert_eq!(g.admit(&good), good);
        let bad = motion([0.0, 0.0, 9.81], [f64::INFINITY, 0.0, 0.0]);
        assert_eq!(g.admit(&bad), good);
        assert_eq!(g.rejected(), 1);
        assert!(g.last_error().is_some());
    }

    #[test]
    fn saturation_keeps_direction_and_replaces_non_finite_values() {
        let b = PlausibilityConfig::default();
        let (mut f, mut w) = ([300.0, 400.0, 0.0], [0.0, 0.0, -20.0]);
        saturate(&mut f, &mut w, &b);
        assert!((norm(&f) - 50.0).abs() < 1e-9 && (f[0] / f[1] - 0.75).abs() < 1e-12);
        assert_eq!(w, [0.0, 0.0, -10.0]);
        let (mut f, mut w) = ([f64::NAN, 0.0, 0.0], [f64::NAN; 3]);
        saturate(&mut f, &mut w, &b);
        assert_eq!(f, [0.0, 0.0, GRAVITY_MPS2]);
        assert_eq!(w, [0.0; 3]);
    }
}
