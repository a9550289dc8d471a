//! The one TOML config schema for the whole stack.
//!
//! Every section has a built-in default ([`Config::default`]), so every
//! command runs without a file. A user file is merged over the default (tables
//! merge key by key, everything else replaces), then `--set key=value`
//! overrides are applied (dotted path, value in TOML syntax), then the result
//! is deserialized with `deny_unknown_fields` and validated. Every error names
//! the key, the value and what is allowed.

pub mod dynamics;
mod error;
pub mod graph;
pub mod input;
pub mod kinematics;
pub mod log;
pub mod mpc;
pub mod plausibility;
pub mod rider;
pub mod servo;
pub mod sim;
pub mod visual;
pub mod washout;
pub mod workspace;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use error::{check, check_all, check_range, ConfigError};

/// The whole stack's configuration.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Bicycle dynamics.
    pub dynamics: dynamics::DynamicsConfig,
    /// Washout filters and fuzzy tuner.
    pub washout: washout::WashoutConfig,
    /// Stewart–Gough platform geometry.
    pub kinematics: kinematics::KinematicsConfig,
    /// Servo-drive emulator.
    pub servo: servo::ServoConfig,
    /// Offline simulator scenarios.
    pub sim: sim::SimConfig,
    /// Multi-process graph runtime and safety supervisor.
    pub graph: graph::GraphConfig,
    /// Logging.
    pub log: log::LogConfig,
    /// Bounds of physically plausible vehicle motion.
    pub plausibility: plausibility::PlausibilityConfig,
    /// Input sources (scenario, joystick, OutSim).
    pub input: input::InputConfig,
    /// The visual-system link (vehicle and platform pose datagrams).
    pub visual: visual::VisualLinkConfig,
}

impl Config {
    /// Load the effective config: default, then `file` merged over it, then
    /// each `key=value` of `sets` applied in order; deserialize and validate.
    pub fn load(file: Option<&Path>, sets: &[String]) -> Result<Config, ConfigError> {
        Self::load_noting(file, sets).map(|(cfg, _)| cfg)
    }

    /// [`Config::load`], and the notes on keys that moved: an old key is
    /// read as its new one, and each note names both, for the caller to
    /// log as a warning (`[input.visual]` is `[visual]` now).
    pub fn load_noting(
        file: Option<&Path>,
        sets: &[String],
    ) -> Result<(Config, Vec<String>), ConfigError> {
        let mut notes = Vec::new();
        let mut tree = Self::default_tree()?;
        if let Some(path) = file {
            let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
            let user: toml::Table =
                text.parse()
                    .map_err(|e: toml::de::Error| ConfigError::Syntax {
                        origin: path.display().to_string(),
                        message: e.to_string(),
                    })?;
            merge(
                &mut tree,
                moved(user, &path.display().to_string(), &mut notes)?,
            );
        }
        for set in sets {
            apply_set(&mut tree, &moved_set(set, &mut notes))?;
        }
        Ok((Self::from_tree(tree)?, notes))
    }

    /// Parse a complete or partial TOML document (merged over the default).
    pub fn from_toml_str(text: &str) -> Result<Config, ConfigError> {
        let mut tree = Self::default_tree()?;
        let user: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ConfigError::Syntax {
                origin: "<string>".into(),
                message: e.to_string(),
            })?;
        merge(&mut tree, moved(user, "<string>", &mut Vec::new())?);
        Self::from_tree(tree)
    }

    /// This config with `sets` applied in order (the `--set key=value`
    /// syntax), deserialized and validated again: the same errors as
    /// [`Config::load`], naming the key, the value and what is allowed.
    pub fn with_sets(&self, sets: &[String]) -> Result<Config, ConfigError> {
        let mut tree = self.tree()?;
        for set in sets {
            apply_set(&mut tree, &moved_set(set, &mut Vec::new()))?;
        }
        Self::from_tree(tree)
    }

    /// This config with its section `section` replaced by the one in the
    /// TOML document `text` (which may hold only that section), merged over
    /// that section's built-in default; validated as [`Config::load`]
    /// validates. `origin` names the text in errors (a preset file).
    pub fn with_section(
        &self,
        section: &str,
        text: &str,
        origin: &str,
    ) -> Result<Config, ConfigError> {
        let mut user: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ConfigError::Syntax {
                    origin: origin.to_string(),
                    message: e.to_string(),
                })?;
        if let Some(other) = user.keys().find(|k| k.as_str() != section) {
            return Err(ConfigError::Schema {
                key: other.clone(),
                message: format!("only a [{section}] section is allowed here"),
            });
        }
        let mut tree = self.tree()?;
        let default_section = Self::default_tree()?
            .remove(section)
            .unwrap_or_else(|| toml::Value::Table(toml::Table::new()));
        let merged = match (default_section, user.remove(section)) {
            (toml::Value::Table(mut d), Some(toml::Value::Table(u))) => {
                merge(&mut d, u);
                toml::Value::Table(d)
            }
            (d, None) => d,
            (_, Some(v)) => {
                return Err(ConfigError::Schema {
                    key: section.to_string(),
                    message: format!("{v} is not a section"),
                })
            }
        };
        tree.insert(section.to_string(), merged);
        Self::from_tree(tree)
    }

    /// One section as a TOML document (`[section]` and its sub-tables), as
    /// `hexacue ctl get` prints it and presets store it.
    pub fn section_toml(&self, section: &str) -> Result<String, ConfigError> {
        let mut tree = self.tree()?;
        let mut one = toml::Table::new();
        if let Some(v) = tree.remove(section) {
            one.insert(section.to_string(), v);
        }
        toml::to_string_pretty(&one).map_err(|e| ConfigError::Schema {
            key: section.to_string(),
            message: format!("does not serialize: {e}"),
        })
    }

    fn tree(&self) -> Result<toml::Table, ConfigError> {
        toml::Table::try_from(self).map_err(|e| ConfigError::Schema {
            key: String::new(),
            message: format!("config does not serialize: {e}"),
        })
    }

    /// The effective config as TOML (what `hexacue config dump` prints).
    pub fn to_toml_string(&self) -> String {
        // Serializing plain data structs to TOML cannot fail.
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialize config: {e}\n"))
    }

    /// Check every value against what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.dynamics.validate()?;
        self.washout.validate()?;
        self.kinematics.validate()?;
        self.servo.validate()?;
        self.sim.validate()?;
        self.graph.validate()?;
        self.log.validate()?;
        self.plausibility.validate()?;
        self.input.validate()?;
        self.visual.validate()?;
        self.washout
            .workspace
            .validate_against(&self.graph.supervisor)?;
        // The drives' demand must be able to follow every command the
        // supervisor lets through.
        let demand = self.servo.control.demand_acceleration_max_mps2;
        if demand > 0.0 {
            error::check(
                "graph.supervisor.leg_acceleration_max_mps2",
                self.graph.supervisor.leg_acceleration_max_mps2,
                self.graph.supervisor.leg_acceleration_max_mps2 <= demand,
                &format!("at most servo.control.demand_acceleration_max_mps2 = {demand} (the drives' demand could not follow it)"),
            )?;
        }
        Ok(())
    }

    fn default_tree() -> Result<toml::Table, ConfigError> {
        toml::Table::try_from(Config::default()).map_err(|e| ConfigError::Schema {
            key: String::new(),
            message: format!("built-in default does not serialize: {e}"),
        })
    }

    fn from_tree(tree: toml::Table) -> Result<Config, ConfigError> {
        let value = toml::Value::Table(tree);
        let cfg: Config = serde_path_to_error::deserialize(value.clone()).map_err(|e| {
            let key = e.path().to_string();
            // The value as given, so the message names it whatever serde says.
            let given = lookup(&value, &key).map(|v| v.to_string());
            let mut message = e.into_inner().to_string();
            // toml appends "\nin `key`"; the key is already in front.
            if let Some(cut) = message.find("\nin `") {
                message.truncate(cut);
            }
            let message = match given {
                Some(v) if !message.contains(&v) => format!("{v} is not allowed: {message}"),
                _ => message,
            };
            ConfigError::Schema { key, message }
        })?;
        cfg.validate()?;
        Ok(cfg)
    }
}

/// The value at dotted `path` (serde_path_to_error's rendering) in `root`.
fn lookup<'a>(root: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut v = root;
    for part in path.split('.') {
        v = match part.split_once('[') {
            Some((name, idx)) => {
                let i: usize = idx.trim_end_matches(']').parse().ok()?;
                v.get(name)?.get(i)?
            }
            None => v.get(part)?,
        };
    }
    Some(v)
}

/// Merge `over` into `base`: tables merge recursively, other values replace.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Sections that moved: (old dotted path, new top-level section).
const MOVED_SECTIONS: [(&str, &str, &str); 1] = [("input", "visual", "visual")];

/// `user` with every moved section under its new name, a note for each;
/// both the old and the new one in one document is an error.
fn moved(
    mut user: toml::Table,
    origin: &str,
    notes: &mut Vec<String>,
) -> Result<toml::Table, ConfigError> {
    for (parent, old, new) in MOVED_SECTIONS {
        let Some(toml::Value::Table(p)) = user.get_mut(parent) else {
            continue;
        };
        let Some(section) = p.remove(old) else {
            continue;
        };
        if user.contains_key(new) {
            return Err(ConfigError::Schema {
                key: format!("{parent}.{old}"),
                message: format!(
                    "{origin} has both [{parent}.{old}] and [{new}]: [{parent}.{old}] is the old name of [{new}]; keep only [{new}]"
                ),
            });
        }
        notes.push(format!(
            "{origin}: [{parent}.{old}] is now [{new}]; read as [{new}] (rename the section)"
        ));
        user.insert(new.to_string(), section);
    }
    Ok(user)
}

/// `set` with a moved section's old key prefix replaced by the new one.
fn moved_set(set: &str, notes: &mut Vec<String>) -> String {
    for (parent, old, new) in MOVED_SECTIONS {
        let prefix = format!("{parent}.{old}.");
        if let Some(rest) = set.trim_start().strip_prefix(&prefix) {
            let key = rest.split('=').next().unwrap_or("").trim();
            notes.push(format!(
                "--set {parent}.{old}.{key} is now --set {new}.{key}; read as {new}.{key}"
            ));
            return format!("{new}.{rest}");
        }
    }
    set.to_string()
}

/// Apply one `dotted.key=value` override.
fn apply_set(tree: &mut toml::Table, set: &str) -> Result<(), ConfigError> {
    let bad = |message: String| ConfigError::BadSet {
        arg: set.to_string(),
        message,
    };
    let (key, raw) = set
        .split_once('=')
        .ok_or_else(|| bad("expected key=value, e.g. washout.mode=\"fuzzy\"".into()))?;
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(bad(
            "the key must be a dotted path such as washout.tilt.rate_limit_deg_s".into(),
        ));
    }
    let value = parse_value(raw).ok_or_else(|| {
        bad(format!(
            "`{raw}` is not a TOML value (numbers: 4.0, arrays: [4.0,4.0], strings: \"fixed\")"
        ))
    })?;
    let parts: Vec<&str> = key.split('.').collect();
    let (last, parents) = parts.split_last().ok_or_else(|| bad("empty key".into()))?;
    let mut table = tree;
    let mut walked = String::new();
    for p in parents {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(p);
        let entry = table
            .entry((*p).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(bad(format!("`{walked}` is a value, not a section"))),
        };
    }
    table.insert((*last).to_string(), value);
    Ok(())
}

/// A TOML value; a bare word (`fuzzy`) is taken as a string for convenience.
fn parse_value(raw: &str) -> Option<toml::Value> {
    let doc = format!("v = {raw}");
    if let Ok(mut t) = doc.parse::<toml::Table>() {
        return t.remove("v");
    }
    let bare = !raw.is_empty()
        && raw
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    bare.then(|| toml::Value::String(raw.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_validates_and_round_trips() {
        let cfg = Config::default();
        cfg.validate().expect("default config is valid");
        let text = cfg.to_toml_string();
        let back = Config::from_toml_str(&text).expect("dump parses");
        assert_eq!(back, cfg);
    }

    #[test]
    fn a_supervisor_faster_than_the_drives_demand_is_refused() {
        let mut cfg = Config::default();
        cfg.graph.supervisor.leg_acceleration_max_mps2 = 6.0;
        let err = cfg
            .validate()
            .expect_err("6 m/s² above the 4 m/s² demand")
            .to_string();
        assert!(
            err.contains("graph.supervisor.leg_acceleration_max_mps2")
                && err.contains("at most servo.control.demand_acceleration_max_mps2 = 4"),
            "{err}"
        );
        // With the drives' limit off (0: each segment at its own velocity)
        // there is nothing to exceed.
        cfg.servo.control.demand_acceleration_max_mps2 = 0.0;
        cfg.washout.workspace.leg_acceleration_max_mps2 = 5.4;
        cfg.validate().expect("no demand limit");
    }

    #[test]
    fn the_old_visual_section_and_key_are_read_with_a_note() {
        let dir = std::env::temp_dir().join(format!("hexacue-moved-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let file = dir.join("old.toml");
        std::fs::write(
            &file,
            "[input.visual]\nvehicle_pose_to = \"127.0.0.1:5000\"\n",
        )
        .expect("write");
        let sets = ["input.visual.platform_pose_to=\"\"".to_string()];
        let (cfg, notes) = Config::load_noting(Some(&file), &sets).expect("old names load");
        assert_eq!(cfg.visual.vehicle_pose_to, "127.0.0.1:5000");
        assert_eq!(cfg.visual.platform_pose_to, "");
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(
            notes[0].contains("[input.visual] is now [visual]"),
            "{notes:?}"
        );
        assert!(
            notes[1].contains("--set visual.platform_pose_to"),
            "{notes:?}"
        );
        // Both names at once is ambiguous: refused, naming both.
        std::fs::write(
            &file,
            "[input.visual]\nvehicle_pose_to = \"\"\n[visual]\nvehicle_pose_to = \"\"\n",
        )
        .expect("write");
        let err = Config::load(Some(&file), &[]).unwrap_err().to_string();
        assert!(
            err.contains("[input.visual]") && err.contains("[visual]"),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unknown_key_is_named() {
        let err = Config::from_toml_str("[washout]\nbogus_key = 1\n").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("bogus_key"), "{msg}");
    }

    #[test]
    fn set_bad_syntax_is_reported() {
        let err = Config::load(None, &["washout".into()]).unwrap_err();
        assert!(matches!(err, ConfigError::BadSet { .. }), "{err}");
        let err = Config::load(None, &["a..b=1".into()]).unwrap_err();
        assert!(matches!(err, ConfigError::BadSet { .. }), "{err}");
    }

    #[test]
    fn wrong_type_names_key_and_value() {
        let err = Config::load(None, &["washout.mode=3".into()]).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("washout.mode") && msg.contains('3'), "{msg}");
        assert!(!msg.contains("\nin `"), "{msg}");
        let err = Config::load(None, &["kinematics.leg_min_m=true".into()]).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("kinematics.leg_min_m") && msg.contains("true"),
            "{msg}"
        );
    }

    #[test]
    fn input_section_loads_and_names_keys() {
        let cfg = Config::from_toml_str(
            "[input]\nsource = \"outsim\"\n[input.outsim]\nallowed_sources = [\"127.0.0.1\", \"::1\"]\n",
        )
        .expect("valid input section");
        assert_eq!(cfg.input.source, input::SourceKind::Outsim);
        assert_eq!(cfg.input.outsim.allowed_addrs().len(), 2);
        let err = Config::load(None, &["input.source=\"wheel\"".into()]).unwrap_err();
        assert!(err.to_string().contains("input.source"), "{err}");
        let err = Config::load(None, &["input.joystick.bogus=1".into()]).unwrap_err();
        assert!(err.to_string().contains("bogus"), "{err}");
        let err = Config::load(None, &["input.outsim.bind=\"0.0.0.0\"".into()]).unwrap_err();
        assert!(err.to_string().contains("input.outsim.bind"), "{err}");
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_text_never_panics(text in "[\\[\\]a-z_.=\"0-9 \n-]{0,200}") {
            if let Ok(cfg) = Config::from_toml_str(&text) {
                proptest::prop_assert!(cfg.validate().is_ok());
            }
        }

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..200)) {
            let _ = Config::from_toml_str(&String::from_utf8_lossy(&bytes));
        }
    }

    #[test]
    fn with_sets_and_with_section_validate_like_load() {
        let cfg = Config::default();
        let fixed = cfg
            .with_sets(&["washout.mode=fixed".into()])
            .expect("valid set");
        assert_eq!(fixed.washout.mode, washout::WashoutMode::Fixed);
        let err = cfg
            .with_sets(&["washout.tilt.rate_limit_deg_s=0.0".into()])
            .expect_err("out of range");
        assert!(
            err.to_string().contains("washout.tilt.rate_limit_deg_s"),
            "{err}"
        );
        let err = cfg
            .with_sets(&["washout.bogus=1".into()])
            .expect_err("unknown key");
        assert!(err.to_string().contains("bogus"), "{err}");
        let text = fixed.section_toml("washout").expect("section");
        assert!(text.starts_with("[washout]"), "{text}");
        let back = cfg
            .with_section("washout", &text, "p.toml")
            .expect("round trip");
        assert_eq!(back, fixed);
        // A partial section is merged over the default section, not over
        // the one in force.
        let partial = fixed
            .with_section(
                "washout",
                "[washout.tilt]\nrate_limit_deg_s = 2.5\n",
                "p.toml",
            )
            .expect("partial");
        assert_eq!(partial.washout.mode, washout::WashoutMode::Fuzzy);
        assert_eq!(partial.washout.tilt.rate_limit_deg_s, 2.5);
        let err = cfg
            .with_section("washout", "[graph]\nstatus_every_frames = 2\n", "p.toml")
            .expect_err("other section");
        assert!(err.to_string().contains("only a [washout]"), "{err}");
    }

    #[test]
    fn set_unknown_section_is_named() {
        let err = Config::load(None, &["nosuch.key=1".into()]).unwrap_err();
        assert!(err.to_string().contains("nosuch"), "{err}");
    }
}
