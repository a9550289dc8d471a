//! One MCAP file of a run: JSON-schema channels, zstd-compressed chunks
//! (or none), a chunk closed and written out at least every flush interval
//! so that a killed recorder leaves a file readable up to its last chunk,
//! and on a clean stop the summary (statistics, indexes) and a
//! `hexacue.recorder` metadata record with the per-topic counts and
//! sequence gaps.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use serde_json::Value;

use crate::topics::{MESSAGE_ENCODING, SCHEMA_ENCODING};
use crate::RecorderError;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Compression {
    /// zstd (what Foxglove, PlotJuggler and the `mcap` CLI read).
    #[default]
    Zstd,
    /// Uncompressed chunks.
    None,
}

/// Counts of one topic in one file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TopicCounts {
    /// Messages written.
    pub messages: u64,
    /// Sequence numbers skipped (frames the recorder never saw).
    pub gaps: u64,
}

/// An MCAP file being written.
pub struct RecordingWriter {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<String, u16>,
    channels: BTreeMap<String, u16>,
    written: u64,
}

impl std::fmt::Debug for RecordingWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingWriter")
            .field("path", &self.path)
            .field("channels", &self.channels.len())
            .field("written", &self.written)
            .finish()
    }
}

impl RecordingWriter {
    /// Create `path` (which must not exist) with `metadata` records
    /// (name → key/value map) written first.
    pub fn create(
        path: &Path,
        compression: Compression,
        metadata: &BTreeMap<String, BTreeMap<String, String>>,
    ) -> Result<Self, RecorderError> {
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|source| RecorderError::Io {
                what: "creating",
                path: path.display().to_string(),
                source,
            })?;
        let opts = mcap::WriteOptions::new()
            .profile("")
            .library(format!("hexacue-recorder {}", env!("CARGO_PKG_VERSION")))
            .compression(match compression {
                Compression::Zstd => Some(mcap::Compression::Zstd),
                Compression::None => None,
            })
            // One thread: the recorder must not take CPU time in bursts.
            .compression_threads(0)
            // Closed by time (`flush`), not by size, in the normal case.
            .chunk_size(Some(4 * 1024 * 1024));
        let mcap_err = |source| RecorderError::Mcap {
            path: path.display().to_string(),
            source,
        };
        let mut writer = opts.create(BufWriter::new(file)).map_err(mcap_err)?;
        for (name, map) in metadata {
            writer
                .write_metadata(&Metadata {
                    name: name.clone(),
                    metadata: map.clone(),
                })
                .map_err(mcap_err)?;
        }
        writer.flush().map_err(mcap_err)?;
        Ok(RecordingWriter {
            path: path.to_path_buf(),
            writer,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            written: 0,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    fn err(&self, source: mcap::McapError) -> RecorderError {
        RecorderError::Mcap {
            path: self.path.display().to_string(),
            source,
        }
    }

    /// The channel of `topic` (created with `schema` named `schema_name`
    /// on first use).
    pub fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &Value,
    ) -> Result<u16, RecorderError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let sid = match self.schemas.get(schema_name) {
            Some(&id) => id,
            None => {
                let data = serde_json::to_vec(schema).unwrap_or_default();
                let id = self
                    .writer
                    .add_schema(schema_name, SCHEMA_ENCODING, &data)
                    .map_err(|e| self.err(e))?;
                self.schemas.insert(schema_name.to_string(), id);
                id
            }
        };
        let id = self
            .writer
            .add_channel(sid, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| self.err(e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    /// Write one message (`log_time_ns`, `publish_time_ns`: ns since the
    /// Unix epoch).
    pub fn write(
        &mut self,
        channel: u16,
        sequence: u64,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecorderError> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: sequence as u32,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| self.err(e))?;
        self.written += 1;
        Ok(())
    }

    /// Close the chunk in progress and write it out to the file (what a
    /// reader of a killed recorder's file gets up to).
    pub fn flush(&mut self) -> Result<(), RecorderError> {
        self.writer.flush().map_err(|e| self.err(e))
    }

    /// Write the final metadata records, the summary and the footer.
    pub fn finish(
        mut self,
        metadata: &BTreeMap<String, BTreeMap<String, String>>,
    ) -> Result<(), RecorderError> {
        for (name, map) in metadata {
            let m = Metadata {
                name: name.clone(),
                metadata: map.clone(),
            };
            self.writer.write_metadata(&m).map_err(|e| self.err(e))?;
        }
        self.writer.finish().map_err(|e| self.err(e))?;
        let path = self.path.display().to_string();
        let mut file = self.writer.into_inner();
        std::io::Write::flush(&mut file).map_err(|source| RecorderError::Io {
            what: "writing",
            path,
            source,
        })
    }
}
