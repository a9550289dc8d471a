//! The named, versioned ride sets of the cue benchmark (`hexacue bench
//! cue`) and the washout tuner (`hexacue tune`).
//!
//! [`CUE_SET_V1`] (`cue-set-v1`) is defined here, in code, so that a table
//! names exactly what it ran: the built-in scenarios, seeded random
//! joystick rides, the surge and sway trapezoids and short pulses of the
//! motion-cueing literature (a 0.5 m/s² trapezoid ramped over 1 s, held
//! 1 s, ramped down over 1 s, as in the measurement and the
//! classical-washout tuning studies), and two braking-and-cornering car
//! rides generated as vehicle motion (they bypass the bicycle dynamics,
//! like a `t_s,f_x,…` CSV fed to `hexacue sim --scenario`). A change to any
//! ride is a new version of the set (`cue-set-v2`), never an edit of v1.
//!
//! The set is split into a training part (what `hexacue tune` maximizes)
//! and a held-out part (what it reports, never sees): every kind of ride
//! is on both sides, with other seeds, amplitudes, axes and timings held
//! out, so a tune that fits the training rides' exact timing and no
//! more shows up as a held-out loss. The built-ins are training rides, so
//! a tuned preset answers for the documented table. docs/cueing.md lists
//! the set.

use anyhow::Result;
use hexacue_common::config::Config;
use hexacue_common::constants::{FRAME_PERIOD_S, GRAVITY_MPS2};
use hexacue_common::UsageError;
use hexacue_input::Scenario;

/// Name of the current ride set.
pub const CUE_SET_V1: &str = "cue-set-v1";

/// Which part of the set a ride is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Maximized by the tuner.
    Train,
    /// Only reported.
    Held,
}

impl Split {
    /// `train` or `held-out`.
    pub fn label(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Held => "held-out",
        }
    }
}

/// Where a ride's frames come from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// A `builtin:` scenario of `hexacue sim` (its length from `[sim]`).
    Builtin(&'static str),
    /// Piecewise-linear vehicle motion on one specific-force axis: rows
    /// `(t_s, value_mps2)`, rest outside, for `duration_s`.
    Profile {
        axis: usize,
        keys: &'static [(f64, f64)],
        duration_s: f64,
    },
    /// A generated car ride (see [`car_rows`]).
    Car(CarRide),
}

/// The two car rides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CarRide {
    A,
    B,
}

/// One ride of a set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ride {
    /// Short name, unique in the set (`figure6`, `surge-trap-0.5`).
    pub name: &'static str,
    /// Training or held-out.
    pub split: Split,
    /// One line on what it is.
    pub description: &'static str,
    source: Source,
}

/// A 0.5 m/s² trapezoid: rest 1 s, ramp 1 s, hold 1 s, ramp down 1 s, rest.
const TRAP_05: &[(f64, f64)] = &[(0.0, 0.0), (1.0, 0.0), (2.0, 0.5), (3.0, 0.5), (4.0, 0.0)];
/// A 1.0 m/s² trapezoid: rest 1 s, ramp 0.5 s, hold 2 s, ramp down 0.5 s.
const TRAP_10: &[(f64, f64)] = &[(0.0, 0.0), (1.0, 0.0), (1.5, 1.0), (3.5, 1.0), (4.0, 0.0)];
/// A 1.0 m/s² pulse of 0.5 s (one-frame edges) after 1 s of rest.
const PULSE_10: &[(f64, f64)] = &[
    (0.0, 0.0),
    (1.0, 0.0),
    (1.02, 1.0),
    (1.52, 1.0),
    (1.54, 0.0),
];

/// `cue-set-v1`: 9 training rides (318 s), 6 held-out rides (188 s).
pub const CUE_SET_V1_RIDES: [Ride; 15] = [
    Ride {
        name: "figure6",
        split: Split::Train,
        description: "builtin:figure6, the bicycle's figure-6 ride (60 s)",
        source: Source::Builtin("builtin:figure6"),
    },
    Ride {
        name: "sine",
        split: Split::Train,
        description: "builtin:sine, the [sim.sine] specific-force sine (default 1 m/s², 0.5 Hz on x, 40 s)",
        source: Source::Builtin("builtin:sine"),
    },
    Ride {
        name: "step",
        split: Split::Train,
        description: "builtin:step, the paper's Fig. 14 ±3 m/s² step on x (30 s)",
        source: Source::Builtin("builtin:step"),
    },
    Ride {
        name: "random:1",
        split: Split::Train,
        description: "builtin:random:1, a seeded joystick ride on the bicycle (60 s)",
        source: Source::Builtin("builtin:random:1"),
    },
    Ride {
        name: "random:2",
        split: Split::Train,
        description: "builtin:random:2 (60 s)",
        source: Source::Builtin("builtin:random:2"),
    },
    Ride {
        name: "surge-trap-0.5",
        split: Split::Train,
        description: "surge trapezoid 0.5 m/s², ramp 1 s / hold 1 s / ramp down 1 s, from t = 1 s (10 s)",
        source: Source::Profile {
            axis: 0,
            keys: TRAP_05,
            duration_s: 10.0,
        },
    },
    Ride {
        name: "sway-trap-0.5",
        split: Split::Train,
        description: "sway trapezoid 0.5 m/s², ramp 1 s / hold 1 s / ramp down 1 s (10 s)",
        source: Source::Profile {
            axis: 1,
            keys: TRAP_05,
            duration_s: 10.0,
        },
    },
    Ride {
        name: "surge-pulse-1.0",
        split: Split::Train,
        description: "surge pulse 1 m/s² for 0.5 s, one-frame edges (8 s)",
        source: Source::Profile {
            axis: 0,
            keys: PULSE_10,
            duration_s: 8.0,
        },
    },
    Ride {
        name: "car-a",
        split: Split::Train,
        description: "car as vehicle motion: brake 4 m/s², left corner 3 m/s², accelerate, right corner, hard brake 6 m/s² (40 s)",
        source: Source::Car(CarRide::A),
    },
    Ride {
        name: "random:3",
        split: Split::Held,
        description: "builtin:random:3 (60 s)",
        source: Source::Builtin("builtin:random:3"),
    },
    Ride {
        name: "random:4",
        split: Split::Held,
        description: "builtin:random:4 (60 s)",
        source: Source::Builtin("builtin:random:4"),
    },
    Ride {
        name: "surge-trap-1.0",
        split: Split::Held,
        description: "surge trapezoid 1 m/s², ramp 0.5 s / hold 2 s / ramp down 0.5 s (10 s)",
        source: Source::Profile {
            axis: 0,
            keys: TRAP_10,
            duration_s: 10.0,
        },
    },
    Ride {
        name: "sway-trap-1.0",
        split: Split::Held,
        description: "sway trapezoid 1 m/s², ramp 0.5 s / hold 2 s / ramp down 0.5 s (10 s)",
        source: Source::Profile {
            axis: 1,
            keys: TRAP_10,
            duration_s: 10.0,
        },
    },
    Ride {
        name: "sway-pulse-1.0",
        split: Split::Held,
        description: "sway pulse 1 m/s² for 0.5 s, one-frame edges (8 s)",
        source: Source::Profile {
            axis: 1,
            keys: PULSE_10,
            duration_s: 8.0,
        },
    },
    Ride {
        name: "car-b",
        split: Split::Held,
        description: "car as vehicle motion: double lane change ±4 m/s², brake 5 m/s², roundabout 3 m/s², accelerate, right bend (40 s)",
        source: Source::Car(CarRide::B),
    },
];

/// The rides of the set `name` (only [`CUE_SET_V1`] so far).
pub fn ride_set(name: &str) -> Result<&'static [Ride]> {
    match name {
        CUE_SET_V1 => Ok(&CUE_SET_V1_RIDES),
        other => Err(UsageError(format!(
            "unknown ride set `{other}`: allowed is {CUE_SET_V1}"
        ))
        .into()),
    }
}

/// The rides of `set` named in `names` (all of them when `names` is
/// empty), in the set's order; an unknown name is an error listing the
/// set's names.
pub fn select(set: &'static [Ride], names: &[String]) -> Result<Vec<Ride>> {
    for n in names {
        if !set.iter().any(|r| r.name == n) {
            let all: Vec<&str> = set.iter().map(|r| r.name).collect();
            return Err(UsageError(format!(
                "unknown ride `{n}`: the set has {}",
                all.join(", ")
            ))
            .into());
        }
    }
    Ok(set
        .iter()
        .filter(|r| names.is_empty() || names.iter().any(|n| n == r.name))
        .copied()
        .collect())
}

impl Ride {
    /// The scenario of this ride under `cfg` (the built-ins read `[sim]`,
    /// vehicle motion is checked against `[plausibility]`).
    pub fn scenario(&self, cfg: &Config) -> Result<Scenario> {
        let sc = match self.source {
            Source::Builtin(spec) => Scenario::parse(spec, cfg)?,
            Source::Profile {
                axis,
                keys,
                duration_s,
            } => {
                let mut rows: Vec<(f64, [f64; 6])> = keys
                    .iter()
                    .map(|&(t, v)| {
                        let mut f = [0.0; 6];
                        f[axis] = v;
                        (t, f)
                    })
                    .collect();
                rows.push((duration_s, [0.0; 6]));
                Scenario::from_csv_str(&motion_csv(&rows), self.name, &cfg.plausibility)?
            }
            Source::Car(which) => {
                Scenario::from_csv_str(&motion_csv(&car_rows(which)), self.name, &cfg.plausibility)?
            }
        };
        Ok(sc)
    }

    /// Frames the ride runs (its scenario's length at 50 Hz).
    pub fn frames(&self, cfg: &Config) -> Result<usize> {
        Ok(frames_of(&self.scenario(cfg)?))
    }
}

/// Frames of a scenario's own length (as `hexacue sim` runs it).
pub fn frames_of(sc: &Scenario) -> usize {
    (sc.duration_s() / FRAME_PERIOD_S).round().max(1.0) as usize
}

/// A vehicle-motion CSV (`t_s,f_x,f_y,f_z,w_x,w_y,w_z`) of rows `(t, [f_x,
/// f_y, f_z − g, w_x, w_y, w_z])`.
fn motion_csv(rows: &[(f64, [f64; 6])]) -> String {
    let mut s = String::from("t_s,f_x,f_y,f_z,w_x,w_y,w_z\n");
    for (t, v) in rows {
        s.push_str(&format!(
            "{t},{},{},{},{},{},{}\n",
            v[0],
            v[1],
            v[2] + GRAVITY_MPS2,
            v[3],
            v[4],
            v[5]
        ));
    }
    s
}

/// `0 → value` over `ramp` from `start`, held, back to 0 over `ramp`
/// ending at `end`, raised-cosine edges (finite jerk, as a driver's
/// pedal and wheel).
fn smooth_pulse(t: f64, start: f64, end: f64, ramp: f64, value: f64) -> f64 {
    let edge = |x: f64| {
        let x = x.clamp(0.0, 1.0);
        0.5 - 0.5 * (std::f64::consts::PI * x).cos()
    };
    value * edge((t - start) / ramp) * edge((end - t) / ramp)
}

/// A car on level ground, every 20 ms: the longitudinal and lateral
/// accelerations of the manoeuvres, the speed integrated from them, the
/// yaw rate `a_y / v` of the path, and a body that pitches 0.4°
/// per m/s² of braking and rolls 0.5° per m/s² of cornering (suspension
/// gradients of an ordinary passenger car, 0.3–0.7°/(m/s²)), whose rates
/// are the roll and pitch rates. x forward, y left, z up (ISO 8855).
fn car_rows(which: CarRide) -> Vec<(f64, [f64; 6])> {
    let (duration_s, v0): (f64, f64) = (40.0, if which == CarRide::A { 20.0 } else { 25.0 });
    let accel = |t: f64| -> (f64, f64) {
        match which {
            CarRide::A => (
                smooth_pulse(t, 2.0, 5.0, 0.4, -4.0)
                    + smooth_pulse(t, 13.0, 18.0, 0.8, 2.0)
                    + smooth_pulse(t, 27.0, 29.5, 0.3, -6.0),
                smooth_pulse(t, 6.0, 12.0, 1.0, 3.0) + smooth_pulse(t, 19.0, 25.0, 1.0, -3.0),
            ),
            CarRide::B => {
                let lane = if (3.0..8.0).contains(&t) {
                    4.0 * (2.0 * std::f64::consts::PI * (t - 3.0) / 2.5).sin()
                } else {
                    0.0
                };
                (
                    smooth_pulse(t, 10.0, 13.0, 0.5, -5.0) + smooth_pulse(t, 25.0, 29.0, 0.6, 3.0),
                    lane + smooth_pulse(t, 15.0, 23.0, 1.0, 3.0)
                        + smooth_pulse(t, 31.0, 36.0, 0.8, -2.0),
                )
            }
        }
    };
    let pitch_per = 0.4f64.to_radians();
    let roll_per = 0.5f64.to_radians();
    let n = (duration_s / FRAME_PERIOD_S).round() as usize;
    let mut rows = Vec::with_capacity(n + 1);
    let mut v = v0;
    for k in 0..=n {
        let t = k as f64 * FRAME_PERIOD_S;
        let (ax, ay) = accel(t);
        // Body angles (nose down when braking: +pitch; right side down in
        // a left turn: +roll) and their rates by central differences.
        let h = 1e-3;
        let (ax1, ay1) = accel(t + h);
        let (ax0, ay0) = accel(t - h);
        let pitch_rate = -pitch_per * (ax1 - ax0) / (2.0 * h);
        let roll_rate = roll_per * (ay1 - ay0) / (2.0 * h);
        let yaw_rate = ay / v.max(1.0);
        rows.push((t, [ax, ay, 0.0, roll_rate, pitch_rate, yaw_rate]));
        v = (v + ax * FRAME_PERIOD_S).max(1.0);
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_set_is_split_and_names_are_unique() {
        let set = ride_set(CUE_SET_V1).expect("set");
        let mut names: Vec<&str> = set.iter().map(|r| r.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), set.len());
        assert!(set.iter().any(|r| r.split == Split::Train));
        assert!(set.iter().any(|r| r.split == Split::Held));
        assert!(ride_set("cue-set-v0").is_err());
        let e = select(set, &["nope".into()]).expect_err("unknown");
        assert!(e.to_string().contains("surge-trap-0.5"), "{e}");
    }
}
