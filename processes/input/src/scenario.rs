//! The scenario type and its sampling.

use std::path::Path;

use hexacue_common::config::plausibility::PlausibilityConfig;
use hexacue_common::config::sim::force_axis_index;
use hexacue_common::config::Config;
use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::wire::{DriverInput, VehicleMotion};

use crate::{builtin, random};

/// Names accepted after `builtin:`.
pub const BUILTIN_NAMES: [&str; 3] = ["figure6", "sine", "step"];

/// What a scenario produces each frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScenarioFrame {
    /// Driver inputs for the bicycle dynamics.
    Driver(DriverInput),
    /// Vehicle motion given directly (bypasses the dynamics).
    Motion(VehicleMotion),
}

/// Which kind of frames a scenario produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioKind {
    /// [`ScenarioFrame::Driver`].
    Driver,
    /// [`ScenarioFrame::Motion`].
    Motion,
}

/// Why a scenario could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// `builtin:NAME` with an unknown name.
    #[error(
        "unknown built-in scenario `{0}`: allowed are builtin:figure6, builtin:sine, builtin:step, builtin:random:SEED (SEED a whole number from 0 to 18446744073709551615)"
    )]
    UnknownBuiltin(String),
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// OS error.
        message: String,
    },
    /// The file is malformed.
    #[error("{path}:{line}:{column}: {message}")]
    Csv {
        /// File path.
        path: String,
        /// 1-based line number.
        line: usize,
        /// 1-based column (field) number.
        column: usize,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A config value the scenario needs is invalid.
    #[error("scenario `{0}`: {1}")]
    Config(String, String),
}

/// One keyframe of driver input; linear interpolation between keyframes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DriverKey {
    pub t_s: f64,
    pub input: DriverInput,
}

/// One row of a vehicle-motion table; linear interpolation between rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotionKey {
    pub t_s: f64,
    pub specific_force_mps2: [f64; 3],
    pub angular_velocity_rad_s: [f64; 3],
}

#[derive(Debug, Clone, PartialEq)]
enum Source {
    Driver(Vec<DriverKey>),
    Motion(Vec<MotionKey>),
    Sine {
        axis: usize,
        frequency_hz: f64,
        amplitude_mps2: f64,
    },
    Step {
        axis: usize,
        amplitude_mps2: f64,
        start_s: f64,
        hold_s: f64,
    },
}

/// A time-indexed source of frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    name: String,
    duration_s: f64,
    source: Source,
}

impl Scenario {
    /// `builtin:NAME` or a path to a CSV file.
    pub fn parse(spec: &str, cfg: &Config) -> Result<Scenario, ScenarioError> {
        match spec.strip_prefix("builtin:") {
            Some(name) => Self::builtin(name, cfg),
            None => Self::from_csv_file(Path::new(spec), &cfg.plausibility),
        }
    }

    /// A built-in scenario; `sine`, `step` and `random:SEED` take their
    /// parameters from `[sim]`.
    pub fn builtin(name: &str, cfg: &Config) -> Result<Scenario, ScenarioError> {
        let bad = |m: String| ScenarioError::Config(name.to_string(), m);
        if let Some(seed) = name.strip_prefix("random:") {
            let seed: u64 = seed
                .parse()
                .map_err(|_| ScenarioError::UnknownBuiltin(name.to_string()))?;
            let r = &cfg.sim.random;
            return Ok(Scenario {
                name: format!("builtin:random:{seed}"),
                duration_s: r.duration_s,
                source: Source::Driver(random::ride(seed, r)),
            });
        }
        match name {
            "figure6" => Ok(Scenario {
                name: "builtin:figure6".into(),
                duration_s: builtin::FIGURE6_DURATION_S,
                source: Source::Driver(builtin::figure6()),
            }),
            "sine" => {
                let s = &cfg.sim.sine;
                let axis = force_axis_index(&s.axis).ok_or_else(|| {
                    bad(format!("sim.sine.axis = \"{}\": allowed x, y, z", s.axis))
                })?;
                Ok(Scenario {
                    name: "builtin:sine".into(),
                    duration_s: s.duration_s,
                    source: Source::Sine {
                        axis,
                        frequency_hz: s.frequency_hz,
                        amplitude_mps2: s.amplitude_mps2,
                    },
                })
            }
            "step" => {
                let s = &cfg.sim.step;
                let axis = force_axis_index(&s.axis)
                    .filter(|a| *a < 2)
                    .ok_or_else(|| bad(format!("sim.step.axis = \"{}\": allowed x, y", s.axis)))?;
                Ok(Scenario {
                    name: "builtin:step".into(),
                    duration_s: s.duration_s,
                    source: Source::Step {
                        axis,
                        amplitude_mps2: s.amplitude_mps2,
                        start_s: s.start_s,
                        hold_s: s.hold_s,
                    },
                })
            }
            other => Err(ScenarioError::UnknownBuiltin(other.to_string())),
        }
    }

    /// Read a CSV scenario (driver inputs or vehicle motion, told apart by
    /// the header); vehicle motion outside `bounds` is refused at its line
    /// and column.
    pub fn from_csv_file(
        path: &Path,
        bounds: &PlausibilityConfig,
    ) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_csv_str(&text, &path.display().to_string(), bounds)
    }

    /// Parse CSV text; `origin` names it in errors.
    pub fn from_csv_str(
        text: &str,
        origin: &str,
        bounds: &PlausibilityConfig,
    ) -> Result<Scenario, ScenarioError> {
        let (source, duration_s) = match crate::csv::parse(text, origin, bounds)? {
            crate::csv::Table::Driver(keys) => {
                let d = keys.last().map_or(0.0, |k| k.t_s);
                (Source::Driver(keys), d)
            }
            crate::csv::Table::Motion(keys) => {
                let d = keys.last().map_or(0.0, |k| k.t_s);
                (Source::Motion(keys), d)
            }
        };
        Ok(Scenario {
            name: origin.to_string(),
            duration_s,
            source,
        })
    }

    /// The name it was built from (`builtin:figure6`, a file path).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Natural length of the scenario, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Which kind of frames [`Scenario::sample`] returns.
    pub fn kind(&self) -> ScenarioKind {
        match self.source {
            Source::Driver(_) => ScenarioKind::Driver,
            _ => ScenarioKind::Motion,
        }
    }

    /// The frame at time `t_s` (linear interpolation between table rows; the
    /// first row before the start, the last row after the end). Allocation-free.
    pub fn sample(&self, t_s: f64) -> ScenarioFrame {
        match &self.source {
            Source::Driver(keys) => ScenarioFrame::Driver(sample_driver(keys, t_s)),
            Source::Motion(keys) => ScenarioFrame::Motion(sample_motion(keys, t_s)),
            Source::Sine {
                axis,
                frequency_hz,
                amplitude_mps2,
            } => {
                let v = amplitude_mps2 * (2.0 * std::f64::consts::PI * frequency_hz * t_s).sin();
                ScenarioFrame::Motion(rest_plus(*axis, v))
            }
            Source::Step {
                axis,
                amplitude_mps2,
                start_s,
                hold_s,
            } => {
                let v = if t_s < *start_s {
                    0.0
                } else if t_s < start_s + hold_s {
                    *amplitude_mps2
                } else if t_s < start_s + 2.0 * hold_s {
                    -amplitude_mps2
                } else {
                    0.0
                };
                ScenarioFrame::Motion(rest_plus(*axis, v))
            }
        }
    }
}

/// Vehicle at rest on level ground, plus `v` on specific-force axis `axis`.
fn rest_plus(axis: usize, v: f64) -> VehicleMotion {
    let mut f = [0.0, 0.0, GRAVITY_MPS2];
    f[axis] += v;
    VehicleMotion {
        specific_force_mps2: f,
        ..VehicleMotion::default()
    }
}

/// Index `i` and fraction `a` such that `t` lies between `times[i]` and `times[i+1]`.
fn locate(n: usize, time: impl Fn(usize) -> f64, t: f64) -> (usize, usize, f64) {
    if n == 0 {
        return (0, 0, 0.0);
    }
    if t <= time(0) || n == 1 {
        return (0, 0, 0.0);
    }
    if t >= time(n - 1) {
        return (n - 1, n - 1, 0.0);
    }
    // Binary search for the last index with time <= t.
    let (mut lo, mut hi) = (0usize, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if time(mid) <= t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let span = time(hi) - time(lo);
    let a = if span > 0.0 {
        (t - time(lo)) / span
    } else {
        0.0
    };
    (lo, hi, a)
}

fn lerp(a: f64, b: f64, w: f64) -> f64 {
    a + (b - a) * w
}

fn sample_driver(keys: &[DriverKey], t: f64) -> DriverInput {
    if keys.is_empty() {
        return DriverInput::default();
    }
    let (i, j, w) = locate(keys.len(), |k| keys[k].t_s, t);
    let (a, b) = (&keys[i].input, &keys[j].input);
    DriverInput {
        steer_rad: lerp(a.steer_rad, b.steer_rad, w),
        pedal_torque_nm: lerp(a.pedal_torque_nm, b.pedal_torque_nm, w),
        brake: lerp(a.brake, b.brake, w),
    }
}

fn sample_motion(keys: &[MotionKey], t: f64) -> VehicleMotion {
    if keys.is_empty() {
        return rest_plus(0, 0.0);
    }
    let (i, j, w) = locate(keys.len(), |k| keys[k].t_s, t);
    let (a, b) = (&keys[i], &keys[j]);
    let mut m = VehicleMotion::default();
    for k in 0..3 {
        m.specific_force_mps2[k] = lerp(a.specific_force_mps2[k], b.specific_force_mps2[k], w);
        m.angular_velocity_rad_s[k] =
            lerp(a.angular_velocity_rad_s[k], b.angular_velocity_rad_s[k], w);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> Config {
        Config::default()
    }

    #[test]
    fn builtins_parse() {
        for n in BUILTIN_NAMES {
            let s = Scenario::parse(&format!("builtin:{n}"), &cfg()).expect(n);
            assert!(s.duration_s() > 1.0);
        }
        assert!(matches!(
            Scenario::parse("builtin:nope", &cfg()),
            Err(ScenarioError::UnknownBuiltin(_))
        ));
    }

    #[test]
    fn random_rides_are_seeded_and_configurable() {
        let a = Scenario::parse("builtin:random:42", &cfg()).expect("random");
        assert_eq!(a.name(), "builtin:random:42");
        assert_eq!(a.kind(), ScenarioKind::Driver);
        assert_eq!(a.duration_s(), cfg().sim.random.duration_s);
        let b = Scenario::parse("builtin:random:42", &cfg()).expect("random");
        let c = Scenario::parse("builtin:random:43", &cfg()).expect("random");
        assert_eq!(a, b, "a seed is one ride");
        assert_ne!(a, c);
        let mut wide = cfg();
        wide.sim.random.steer_amplitude_rad = 0.78;
        wide.sim.random.duration_s = 10.0;
        let w = Scenario::parse("builtin:random:42", &wide).expect("random");
        assert_eq!(w.duration_s(), 10.0);
        let mut most: f64 = 0.0;
        let mut t = 0.0;
        while t < 10.0 {
            if let ScenarioFrame::Driver(d) = w.sample(t) {
                most = most.max(d.steer_rad.abs());
            }
            t += 0.02;
        }
        assert!(most > 0.3 && most <= 0.78, "{most}");
        for bad in [
            "builtin:random",
            "builtin:random:",
            "builtin:random:x",
            "builtin:random:-1",
        ] {
            let e = Scenario::parse(bad, &cfg()).expect_err(bad).to_string();
            assert!(e.contains("builtin:random:SEED"), "{e}");
        }
    }

    #[test]
    fn sine_has_configured_amplitude_and_rest_gravity() {
        let s = Scenario::builtin("sine", &cfg()).expect("sine");
        let c = cfg().sim.sine;
        let quarter = 0.25 / c.frequency_hz;
        let ScenarioFrame::Motion(m) = s.sample(quarter) else {
            panic!("sine gives motion")
        };
        assert!((m.specific_force_mps2[0] - c.amplitude_mps2).abs() < 1e-9);
        assert!((m.specific_force_mps2[2] - GRAVITY_MPS2).abs() < 1e-12);
    }

    #[test]
    fn step_goes_up_then_down_then_rests() {
        let s = Scenario::builtin("step", &cfg()).expect("step");
        let c = cfg().sim.step;
        let fx = |t: f64| match s.sample(t) {
            ScenarioFrame::Motion(m) => m.specific_force_mps2[0],
            ScenarioFrame::Driver(_) => f64::NAN,
        };
        assert_eq!(fx(c.start_s - 0.1), 0.0);
        assert_eq!(fx(c.start_s + 0.1), c.amplitude_mps2);
        assert_eq!(fx(c.start_s + c.hold_s + 0.1), -c.amplitude_mps2);
        assert_eq!(fx(c.start_s + 2.0 * c.hold_s + 0.1), 0.0);
    }

    #[test]
    fn driver_interpolates_and_holds_ends() {
        let csv = "t_s,steer_rad,pedal_torque_nm,brake\n0,0,0,0\n2,0.2,10,0.5\n";
        let s = Scenario::from_csv_str(csv, "mem", &Default::default()).expect("parses");
        assert_eq!(s.kind(), ScenarioKind::Driver);
        let ScenarioFrame::Driver(d) = s.sample(1.0) else {
            panic!()
        };
        assert!((d.steer_rad - 0.1).abs() < 1e-12);
        assert!((d.pedal_torque_nm - 5.0).abs() < 1e-12);
        let ScenarioFrame::Driver(d) = s.sample(9.0) else {
            panic!()
        };
        assert_eq!(d.brake, 0.5);
        let ScenarioFrame::Driver(d) = s.sample(-1.0) else {
            panic!()
        };
        assert_eq!(d.pedal_torque_nm, 0.0);
    }

    #[test]
    fn figure6_has_accelerate_left_right_brake() {
        let s = Scenario::builtin("figure6", &cfg()).expect("figure6");
        let mut saw = [false; 4];
        let mut t = 0.0;
        while t < s.duration_s() {
            if let ScenarioFrame::Driver(d) = s.sample(t) {
                saw[0] |= d.pedal_torque_nm > 0.0;
                saw[1] |= d.steer_rad > 0.0;
                saw[2] |= d.steer_rad < 0.0;
                saw[3] |= d.brake > 0.0;
            }
            t += 0.02;
        }
        assert_eq!(saw, [true; 4]);
    }
}
