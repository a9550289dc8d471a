//! The recorder: every topic of a running graph into MCAP files, and the
//! reader that `hexacue export`, `hexacue report` and the tests use.
//!
//! - [`schema`]: a JSON schema for each message type, derived from its
//!   serialized form.
//! - [`topics`]: which topics are recorded and how a sample becomes JSON.
//! - [`writer`]: one MCAP file (zstd chunks, JSON-schema channels, chunks
//!   closed at least every `flush_ms`, summary written on a clean stop).
//! - [`read`]: a recording (a run directory of files, or one file) back
//!   into memory; files without a summary (a killed recorder) read up to
//!   their last complete chunk.
//! - [`node`]: the process `hexacue node recorder`, a consumer only.
//!
//! ```no_run
//! let rec = hexacue_recorder::read::Recording::open(std::path::Path::new("runs/20250101-120000"))
//!     .expect("a recording");
//! for (topic, messages) in &rec.topics {
//!     println!("{topic}: {} messages", messages.len());
//! }
//! ```

pub mod node;
pub mod read;
pub mod schema;
pub mod topics;
pub mod writer;

/// What went wrong writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// A file or directory operation failed.
    #[error("{what} {path}: {source}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP library refused a write or could not parse a file.
    #[error("{path}: {source}")]
    Mcap {
        /// The file.
        path: String,
        /// What the MCAP library said.
        source: mcap::McapError,
    },
    /// A path holds no recording.
    #[error("{path}: {why}")]
    NotARecording {
        /// The path.
        path: String,
        /// Why not.
        why: String,
    },
}
