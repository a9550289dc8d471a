//! Ride fixtures: the built-in scenarios of `hexacue-input` sampled at the
//! 20 ms frame rate, so tests and benches use the one figure6 table instead
//! of copies.

use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::{DriverInput, VehicleMotion};
use hexacue_input::{Scenario, ScenarioFrame};

/// The driver inputs of `spec` (a driver-input scenario such as
/// `builtin:figure6`) for `duration_s`, one per frame.
pub fn driver_inputs(spec: &str, duration_s: f64) -> Vec<DriverInput> {
    let cfg = Config::default();
    let scenario = Scenario::parse(spec, &cfg).expect("a valid built-in scenario");
    frames(duration_s)
        .map(|t| match scenario.sample(t) {
            ScenarioFrame::Driver(d) => d,
            ScenarioFrame::Motion(_) => panic!("{spec} is not a driver-input scenario"),
        })
        .collect()
}

/// The vehicle motion of `spec` (a motion scenario such as `builtin:sine`)
/// under `cfg` for `duration_s`, one per frame.
pub fn motions(spec: &str, cfg: &Config, duration_s: f64) -> Vec<VehicleMotion> {
    let scenario = Scenario::parse(spec, cfg).expect("a valid built-in scenario");
    frames(duration_s)
        .map(|t| match scenario.sample(t) {
            ScenarioFrame::Motion(m) => m,
            ScenarioFrame::Driver(_) => panic!("{spec} is not a vehicle-motion scenario"),
        })
        .collect()
}

/// The figure6 ride's driver inputs for `duration_s`, one per frame.
pub fn figure6_inputs(duration_s: f64) -> Vec<DriverInput> {
    driver_inputs("builtin:figure6", duration_s)
}

/// Frame start times `0, 20 ms, …` below `duration_s`.
fn frames(duration_s: f64) -> impl Iterator<Item = f64> {
    let n = (duration_s / FRAME_PERIOD_S).round() as u64;
    (0..n).map(|k| k as f64 * FRAME_PERIOD_S)
}

/// Driver inputs interpolated linearly between `(t_s, steer_rad,
/// pedal_torque_nm, brake)` keys (held before the first and after the
/// last), one per frame for `frames` frames.
pub fn keyframed(keys: &[(f64, f64, f64, f64)], frames: usize) -> Vec<DriverInput> {
    (0..frames)
        .map(|k| {
            let t = k as f64 * FRAME_PERIOD_S;
            let i = keys.partition_point(|k| k.0 <= t);
            let (a, b) = (keys[i.saturating_sub(1)], keys[i.min(keys.len() - 1)]);
            let f = if b.0 > a.0 {
                ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            DriverInput {
                steer_rad: a.1 + f * (b.1 - a.1),
                pedal_torque_nm: a.2 + f * (b.2 - a.2),
                brake: a.3 + f * (b.3 - a.3),
            }
        })
        .collect()
}
