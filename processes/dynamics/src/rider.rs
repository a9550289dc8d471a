//! The human on the bicycle: the legs' power (critical-power model) and the
//! hands on the handlebar (lag and rate limit). Both advance once per frame.

use hexacue_common::config::rider::{RiderConfig, SteeringConfig};

/// The rider's power: Morton's three-parameter critical-power model with
/// Skiba's differential W′ balance.
///
/// The power available is `P_peak − (P_peak − CP)·W′_used/W′`: the peak power
/// with W′ full, falling linearly to the sustained (critical) power CP as
/// W′ is spent. Each frame, a mean power P above CP spends `(P − CP)·dt`;
/// below it, `W′_used` recovers at the rate `(CP − P)·W′_used/W′`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rider {
    cp_w: f64,
    peak_w: f64,
    capacity_j: f64,
    used_j: f64,
}

impl Rider {
    /// Fresh rider (W′ full) from a validated config.
    pub fn new(cfg: &RiderConfig) -> Self {
        Rider {
            cp_w: cfg.sustained_power_w,
            peak_w: cfg.peak_power_w,
            capacity_j: cfg.anaerobic_capacity_j,
            used_j: 0.0,
        }
    }

    /// Power the rider can give now, W.
    pub fn available_power_w(&self) -> f64 {
        self.peak_w - (self.peak_w - self.cp_w) * (self.used_j / self.capacity_j)
    }

    /// W′ spent, J (0 = fresh, the capacity = only the sustained power left).
    pub fn used_j(&self) -> f64 {
        self.used_j
    }

    /// Set the W′ spent (clamped into 0 … capacity; NaN → 0).
    pub fn set_used_j(&mut self, used_j: f64) {
        self.used_j = if used_j.is_finite() {
            used_j.clamp(0.0, self.capacity_j)
        } else {
            0.0
        };
    }

    /// Account for a frame of `dt_s` at the mean power `power_w`.
    pub fn after_frame(&mut self, power_w: f64, dt_s: f64) {
        let excess = power_w - self.cp_w;
        let used = if excess > 0.0 {
            self.used_j + excess * dt_s
        } else {
            // (CP − P)·dt/W′ ≤ CP·0.1 s/W′: explicit Euler is accurate here.
            self.used_j * (1.0 + excess * dt_s / self.capacity_j).max(0.0)
        };
        self.used_j = used.clamp(0.0, self.capacity_j);
    }
}

/// The handlebar: a first-order lag behind the input (if configured), then
/// a rate limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steering {
    rate_max_rad_s: f64,
    lag_s: f64,
    angle_rad: f64,
}

impl Steering {
    /// Straight ahead, from a validated config.
    pub fn new(cfg: &SteeringConfig) -> Self {
        Steering {
            rate_max_rad_s: cfg.rate_max_deg_s.to_radians(),
            lag_s: cfg.lag_s,
            angle_rad: 0.0,
        }
    }

    /// The handlebar angle, rad.
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// Put the handlebar at `angle_rad` (non-finite → 0).
    pub fn set(&mut self, angle_rad: f64) {
        self.angle_rad = if angle_rad.is_finite() {
            angle_rad
        } else {
            0.0
        };
    }

    /// Move toward `input_rad` over a frame of `dt_s`; returns the new angle.
    /// Exact for the lag (the input held over the frame), then rate-limited.
    pub fn update(&mut self, input_rad: f64, dt_s: f64) -> f64 {
        let mut target = input_rad;
        if self.lag_s > 0.0 {
            let k = 1.0 - (-dt_s / self.lag_s).exp();
            target = self.angle_rad + (input_rad - self.angle_rad) * k;
        }
        let step = self.rate_max_rad_s * dt_s;
        self.angle_rad += (target - self.angle_rad).clamp(-step, step);
        self.angle_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_falls_from_peak_to_sustained_and_recovers() {
        let cfg = RiderConfig::default();
        let mut r = Rider::new(&cfg);
        assert_eq!(r.available_power_w(), cfg.peak_power_w);
        // All-out: P = available every frame; W′ empties with
        // τ = W′/(peak − CP), so the power decays exponentially toward CP.
        let dt = 0.02;
        let tau = cfg.anaerobic_capacity_j / (cfg.peak_power_w - cfg.sustained_power_w);
        let mut t = 0.0;
        while t < tau - 1e-9 {
            let p = r.available_power_w();
            r.after_frame(p, dt);
            t += dt;
        }
        let expect =
            cfg.sustained_power_w + (cfg.peak_power_w - cfg.sustained_power_w) * (-1.0f64).exp();
        let got = r.available_power_w();
        assert!((got - expect).abs() < 2.0, "{got} vs {expect}");
        // Never below CP, never above the peak.
        for _ in 0..100_000 {
            r.after_frame(5000.0, dt);
        }
        assert_eq!(r.available_power_w(), cfg.sustained_power_w);
        // Resting recovers with τ = W′/CP (≈ 67 s with the defaults).
        let low = r.used_j();
        for _ in 0..3000 {
            r.after_frame(0.0, dt);
        }
        let expect = low * (-60.0 * cfg.sustained_power_w / cfg.anaerobic_capacity_j).exp();
        assert!(
            (r.used_j() - expect).abs() < 1e-3 * low,
            "{} vs {expect}",
            r.used_j()
        );
        r.set_used_j(f64::NAN);
        assert_eq!(r.used_j(), 0.0);
    }

    #[test]
    fn handlebar_is_rate_limited_and_lags() {
        let cfg = SteeringConfig::default();
        let mut s = Steering::new(&cfg);
        let step = cfg.rate_max_deg_s.to_radians() * 0.02;
        assert!((s.update(1.0, 0.02) - step).abs() < 1e-15);
        for _ in 0..100 {
            s.update(0.5, 0.02);
        }
        assert_eq!(s.angle_rad(), 0.5);
        let mut lagged = Steering::new(&SteeringConfig {
            lag_s: 0.1,
            rate_max_deg_s: 10_000.0,
        });
        // After one time constant a step is 63 % done.
        for _ in 0..5 {
            lagged.update(0.2, 0.02);
        }
        let got = lagged.angle_rad() / 0.2;
        assert!((got - (1.0 - (-1.0f64).exp())).abs() < 1e-12, "{got}");
    }
}
