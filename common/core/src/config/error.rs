//! Config errors and validation helpers.

use std::fmt::Display;

/// What was wrong with a configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// OS error.
        message: String,
    },
    /// The file is not valid TOML.
    #[error("{origin}: not valid TOML: {message}")]
    Syntax {
        /// Where the text came from.
        origin: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// A key is unknown, missing or has the wrong type.
    #[error("config key `{key}`: {message}")]
    Schema {
        /// Dotted path of the key.
        key: String,
        /// What serde said.
        message: String,
    },
    /// A value is outside what is allowed.
    #[error("config key `{key}` = {value} is not allowed: {allowed}")]
    Invalid {
        /// Dotted path of the key.
        key: String,
        /// The offending value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A `--set` argument is malformed.
    #[error("--set {arg}: {message}")]
    BadSet {
        /// The argument as given.
        arg: String,
        /// What is wrong with it.
        message: String,
    },
}

impl ConfigError {
    /// An [`ConfigError::Invalid`] for `key`.
    pub fn invalid(key: &str, value: impl Display, allowed: impl Display) -> Self {
        ConfigError::Invalid {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// `Ok` when `ok`, else an [`ConfigError::Invalid`] naming `key`, `value`, `allowed`.
pub fn check(key: &str, value: impl Display, ok: bool, allowed: &str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::invalid(key, value, allowed))
    }
}

/// `value` must be finite and within `[lo, hi]`.
pub fn check_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    check(
        key,
        value,
        value.is_finite() && value >= lo && value <= hi,
        &format!("a number from {lo} to {hi}"),
    )
}

/// Every element of `values` must be finite and within `[lo, hi]`; the error
/// names the element as `key[i]`.
pub fn check_all(key: &str, values: &[f64], lo: f64, hi: f64) -> Result<(), ConfigError> {
    for (i, v) in values.iter().enumerate() {
        check_range(&format!("{key}[{i}]"), *v, lo, hi)?;
    }
    Ok(())
}
