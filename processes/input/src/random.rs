//! `builtin:random:SEED`: a random joystick ride, generated once into
//! keyframes (so sampling stays allocation-free and linear like any table).
//!
//! The stream is SplitMix64 (Steele, Lea & Flood 2014), seeded by SEED:
//! integer arithmetic only, so a seed gives the same ride on every machine.
//! Each change draws, in this order: the time to the next change
//! (uniform in `change_min_s … change_max_s`), the steer (uniform in
//! ±`steer_amplitude_rad`), whether it brakes (`brake_probability`), and
//! the brake (0.2 … `brake_max`) or the pedal torque
//! (0 … `pedal_torque_max_nm`). The stick moves to the new values in
//! `ramp_s` and holds them until the next change.

use hexacue_common::config::sim::RandomConfig;
use hexacue_common::wire::DriverInput;

use crate::scenario::DriverKey;

/// SplitMix64.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// The keyframes of the ride of `seed` with `cfg`, over `cfg.duration_s`.
pub(crate) fn ride(seed: u64, cfg: &RandomConfig) -> Vec<DriverKey> {
    let mut rng = SplitMix64::new(seed);
    let mut keys = vec![DriverKey {
        t_s: 0.0,
        input: DriverInput::default(),
    }];
    let mut t = 0.0;
    let mut last = DriverInput::default();
    while t < cfg.duration_s {
        let hold = rng.uniform(cfg.change_min_s, cfg.change_max_s);
        let steer_rad = rng.uniform(-cfg.steer_amplitude_rad, cfg.steer_amplitude_rad);
        let brakes = rng.unit() < cfg.brake_probability;
        let amount = rng.unit();
        let next = if brakes {
            DriverInput {
                steer_rad,
                pedal_torque_nm: 0.0,
                brake: 0.2 * cfg.brake_max + 0.8 * cfg.brake_max * amount,
            }
        } else {
            DriverInput {
                steer_rad,
                pedal_torque_nm: cfg.pedal_torque_max_nm * amount,
                brake: 0.0,
            }
        };
        if t > 0.0 {
            // Hold the previous values up to the change.
            keys.push(DriverKey {
                t_s: t,
                input: last,
            });
        }
        keys.push(DriverKey {
            t_s: t + cfg.ramp_s.max(1e-6),
            input: next,
        });
        last = next;
        t += hold;
    }
    keys
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_its_reference_values() {
        // First outputs for seed 0 (the reference implementation's).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let mut u = SplitMix64::new(7);
        for _ in 0..10_000 {
            let x = u.unit();
            assert!((0.0..1.0).contains(&x));
        }
    }

    #[test]
    fn ride_stays_in_range_and_times_increase() {
        let cfg = RandomConfig::default();
        for seed in 0..50 {
            let keys = ride(seed, &cfg);
            assert!(keys.windows(2).all(|w| w[1].t_s > w[0].t_s), "seed {seed}");
            assert!(keys.last().map_or(0.0, |k| k.t_s) >= cfg.duration_s - cfg.change_max_s);
            for k in &keys {
                let i = k.input;
                assert!(i.steer_rad.abs() <= cfg.steer_amplitude_rad);
                assert!((0.0..=cfg.pedal_torque_max_nm).contains(&i.pedal_torque_nm));
                assert!((0.0..=cfg.brake_max).contains(&i.brake));
                assert!(i.brake == 0.0 || i.pedal_torque_nm == 0.0);
            }
        }
        assert_ne!(ride(1, &cfg), ride(2, &cfg));
        assert_eq!(ride(3, &cfg), ride(3, &cfg));
    }
}
