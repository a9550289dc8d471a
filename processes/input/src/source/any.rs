//! The source chosen by `input.source`, as one type (enum dispatch, no box).

use hexacue_common::config::input::SourceKind;
use hexacue_common::config::Config;

use crate::scenario::{Scenario, ScenarioError};

use super::joystick::JoystickSource;
use super::outsim::{OutSimError, OutSimSource};
use super::scenario::{AtEnd, ScenarioSource};
use super::{OutputKind, Source, SourceFrame};

/// Why the configured source could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SourceError {
    /// `input.scenario` (or `--scenario`) did not load; the message is the
    /// scenario's own, the same `hexacue sim` prints.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The OutSim listener did not start.
    #[error(transparent)]
    OutSim(#[from] OutSimError),
}

/// One of the built-in sources.
// Built once per process and polled in place; the size difference (fixed
// receive buffers) costs nothing, a box would only add an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum AnySource {
    /// `input.source = "scenario"`.
    Scenario(ScenarioSource),
    /// `input.source = "joystick"`.
    Joystick(JoystickSource),
    /// `input.source = "outsim"`.
    OutSim(OutSimSource),
}

impl SourceError {
    /// True when the user must fix the config (exit code 2): a scenario
    /// that does not load, a bind address that does not parse. A bind that
    /// fails (port in use) is a runtime failure.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            SourceError::Scenario(_) | SourceError::OutSim(OutSimError::BadAddress(_))
        )
    }
}

impl AnySource {
    /// The source `cfg.input.source` names, set up from `cfg` (validated).
    /// A joystick is opened on the first poll (a missing device is not an
    /// error: the source publishes the safe neutral and retries); the OutSim
    /// socket is bound here.
    pub fn from_config(cfg: &Config, at_end: AtEnd) -> Result<AnySource, SourceError> {
        Ok(match cfg.input.source {
            SourceKind::Scenario => AnySource::Scenario(ScenarioSource::new(
                Scenario::parse(&cfg.input.scenario, cfg)?,
                at_end,
            )),
            SourceKind::Joystick => AnySource::Joystick(JoystickSource::new(&cfg.input.joystick)),
            SourceKind::Outsim => AnySource::OutSim(OutSimSource::bind(&cfg.input.outsim)?),
        })
    }
}

impl Source for AnySource {
    fn output_kind(&self) -> OutputKind {
        match self {
            AnySource::Scenario(s) => s.output_kind(),
            AnySource::Joystick(s) => s.output_kind(),
            AnySource::OutSim(s) => s.output_kind(),
        }
    }

    fn poll(&mut self, now_ns: u64) -> SourceFrame {
        match self {
            AnySource::Scenario(s) => s.poll(now_ns),
            AnySource::Joystick(s) => s.poll(now_ns),
            AnySource::OutSim(s) => s.poll(now_ns),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_is_built_from_config() {
        let mut cfg = Config::default();
        let s = AnySource::from_config(&cfg, AtEnd::Hold).expect("scenario");
        assert!(matches!(s, AnySource::Scenario(_)));
        assert_eq!(s.output_kind(), OutputKind::Driver);
        cfg.input.source = SourceKind::Joystick;
        cfg.input.joystick.device = "/nonexistent/js9".into();
        let mut s = AnySource::from_config(&cfg, AtEnd::Hold).expect("joystick");
        assert!(s.poll(0).flags.has(super::super::SourceFlags::DEVICE_LOST));
        cfg.input.source = SourceKind::Outsim;
        cfg.input.outsim.bind = "127.0.0.1:0".into();
        let s = AnySource::from_config(&cfg, AtEnd::Hold).expect("outsim");
        assert_eq!(s.output_kind(), OutputKind::Motion);
        cfg.input.source = SourceKind::Scenario;
        cfg.input.scenario = "builtin:nope".into();
        let e = AnySource::from_config(&cfg, AtEnd::Hold).expect_err("unknown");
        assert!(matches!(e, SourceError::Scenario(_)) && e.is_usage(), "{e}");
        assert!(e.to_string().contains("nope"), "{e}");
    }
}
