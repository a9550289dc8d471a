//! Axis calibration: a raw `js_event` value to a normalised one.

use hexacue_common::config::input::{AxisConfig, AxisMode};

/// One calibrated axis (built from an [`AxisConfig`] of a validated config).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMapping {
    /// Device axis number; `None`: not mapped (output 0).
    pub axis: Option<u8>,
    bipolar: bool,
    min: f64,
    center: f64,
    max: f64,
    dead_zone: f64,
    invert: bool,
    expo: f64,
}

impl AxisMapping {
    /// From the config section (assumed validated: min < center < max).
    pub fn new(c: &AxisConfig) -> Self {
        AxisMapping {
            axis: c.axis_number(),
            bipolar: c.mode == AxisMode::Bipolar,
            min: f64::from(c.min),
            center: f64::from(c.center),
            max: f64::from(c.max),
            dead_zone: c.dead_zone.clamp(0.0, 0.5),
            invert: c.invert,
            expo: c.expo.clamp(0.0, 1.0),
        }
    }

    /// The normalised value of `raw`: −1…1 (bipolar) or 0…1 (unipolar).
    ///
    /// Calibrate and clamp, invert, apply the dead zone (around 0 for a
    /// bipolar axis, at the low end for a unipolar one; the rest re-scaled to
    /// stay continuous), then expo `(1 − e)·x + e·x³`.
    pub fn map(&self, raw: i32) -> f64 {
        let r = f64::from(raw);
        if self.bipolar {
            let mut x = if r >= self.center {
                (r - self.center) / (self.max - self.center).max(1.0)
            } else {
                (r - self.center) / (self.center - self.min).max(1.0)
            }
            .clamp(-1.0, 1.0);
            if self.invert {
                x = -x;
            }
            let a = x.abs();
            let a = if a <= self.dead_zone {
                0.0
            } else {
                (a - self.dead_zone) / (1.0 - self.dead_zone)
            };
            let a = (1.0 - self.expo) * a + self.expo * a * a * a;
            a.copysign(x)
        } else {
            let mut x = ((r - self.min) / (self.max - self.min).max(1.0)).clamp(0.0, 1.0);
            if self.invert {
                x = 1.0 - x;
            }
            let x = if x <= self.dead_zone {
                0.0
            } else {
                (x - self.dead_zone) / (1.0 - self.dead_zone)
            };
            (1.0 - self.expo) * x + self.expo * x * x * x
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn axis(mode: AxisMode, invert: bool, dead_zone: f64, expo: f64) -> AxisMapping {
        AxisMapping::new(&AxisConfig {
            axis: 0,
            mode,
            min: -32767,
            center: 0,
            max: 32767,
            dead_zone,
            invert,
            expo,
        })
    }

    #[test]
    fn bipolar_ends_center_dead_zone_invert() {
        let a = axis(AxisMode::Bipolar, false, 0.1, 0.0);
        assert_eq!(a.map(0), 0.0);
        assert_eq!(a.map(3000), 0.0, "inside the dead zone");
        assert!((a.map(32767) - 1.0).abs() < 1e-12);
        assert!((a.map(-32768) + 1.0).abs() < 1e-12, "clamped");
        // Just outside the dead zone the output starts at 0 (continuous).
        assert!(a.map(3400) > 0.0 && a.map(3400) < 0.01);
        let inv = axis(AxisMode::Bipolar, true, 0.0, 0.0);
        assert!((inv.map(16384) + 0.5).abs() < 1e-4);
    }

    #[test]
    fn expo_flattens_the_middle_keeps_the_ends() {
        let lin = axis(AxisMode::Bipolar, false, 0.0, 0.0);
        let exp = axis(AxisMode::Bipolar, false, 0.0, 0.5);
        assert!(exp.map(8000).abs() < lin.map(8000).abs());
        assert!((exp.map(32767) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn unipolar_pedal() {
        let a = axis(AxisMode::Unipolar, false, 0.0, 0.0);
        assert_eq!(a.map(-32767), 0.0);
        assert!((a.map(0) - 0.5).abs() < 1e-4);
        assert!((a.map(32767) - 1.0).abs() < 1e-12);
        let inv = axis(AxisMode::Unipolar, true, 0.0, 0.0);
        assert!((inv.map(-32767) - 1.0).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn output_bounded_and_monotonic(
            raw in any::<i32>(), d in 0.0f64..0.5, e in 0.0f64..1.0, bip in any::<bool>()
        ) {
            let mode = if bip { AxisMode::Bipolar } else { AxisMode::Unipolar };
            let a = axis(mode, false, d, e);
            let y = a.map(raw);
            prop_assert!(y.is_finite() && (-1.0..=1.0).contains(&y));
            if raw < i32::MAX {
                prop_assert!(a.map(raw + 1) >= y);
            }
        }
    }
}
