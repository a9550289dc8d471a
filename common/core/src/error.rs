//! The one error type for "the user must fix this" that is not a config
//! error: a bad command-line value, a launch-file or scenario mistake found
//! outside the config loader. Mapped to exit status 2 (see the `hexacue`
//! crate's `exit` module, the one place that maps errors to exit codes).

/// A usage or input error: the message names what was wrong and what is
/// allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);
