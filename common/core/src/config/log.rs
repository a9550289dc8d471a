//! `[log]` section: what the processes and the CLI log. The one way to set
//! the log level: this key, or the global `--log FILTER` flag of `hexacue`,
//! which overrides it (and which `hexacue run` passes on to its processes).

use serde::{Deserialize, Serialize};

use super::{check, ConfigError};

/// `[log]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// Log filter in `tracing`'s EnvFilter syntax: a level (`error`, `warn`,
    /// `info`, `debug`, `trace`, `off`) or comma-separated `target=level`
    /// directives, e.g. `"warn,hexacue_runtime=debug"`.
    pub filter: String,
}

impl Default for LogConfig {
    fn default() -> Self {
        // Quiet by default: warnings and errors only; the launcher's own
        // lines and summaries are printed, not logged.
        LogConfig {
            filter: "warn".into(),
        }
    }
}

/// Characters a filter may contain (EnvFilter directives without spans).
fn filter_chars_ok(filter: &str) -> bool {
    filter
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "_,=:.-".contains(c))
}

impl LogConfig {
    /// Check the filter's shape (the tracing subscriber parses it fully).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "log.filter",
            format!("{:?}", self.filter),
            !self.filter.is_empty() && self.filter.len() <= 200 && filter_chars_ok(&self.filter),
            "a tracing filter such as \"warn\" or \"info,hexacue_runtime=debug\" \
             (levels error|warn|info|debug|trace|off; letters, digits and _ , = : . -)",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_are_checked() {
        assert!(LogConfig::default().validate().is_ok());
        let ok = LogConfig {
            filter: "info,hexacue_runtime=debug".into(),
        };
        assert!(ok.validate().is_ok());
        for bad in ["", "warn; rm -rf", "a b"] {
            let e = LogConfig { filter: bad.into() }
                .validate()
                .expect_err("refused");
            assert!(e.to_string().contains("log.filter"), "{e}");
        }
    }
}
