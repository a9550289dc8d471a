//! A recording back into memory: a run directory (`runs/<timestamp>/`,
//! every `recording-NNN.mcap` in order, one per recorder start) or one
//! `.mcap` file. Files are read linearly, chunk by chunk, without needing
//! their summary, so the file of a killed recorder reads up to its last
//! complete chunk (the rest is reported as `truncated`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hexacue_common::wire::FrameHeader;
use mcap::records::Record;
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::RecorderError;

/// One recorded message.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// When it was published (ns since the Unix epoch).
    pub log_time_ns: u64,
    /// Its JSON.
    pub value: Value,
}

impl Message {
    /// Its frame header (sequence and CLOCK_MONOTONIC times).
    pub fn header(&self) -> FrameHeader {
        let n = |k: &str| self.value.get(k).and_then(Value::as_u64).unwrap_or(0);
        FrameHeader {
            seq: n("seq"),
            origin_time_ns: n("origin_time_ns"),
            publish_time_ns: n("publish_time_ns"),
        }
    }
}

/// A whole recording.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The files read, in order.
    pub files: Vec<PathBuf>,
    /// Files that ended without a summary or mid-record (a killed
    /// recorder), with what the reader said.
    pub truncated: Vec<(PathBuf, String)>,
    /// Metadata records by name (the last one of a name wins; `hexacue`,
    /// `hexacue.config`, `hexacue.recorder`).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages by topic, in file order.
    pub topics: BTreeMap<String, Vec<Message>>,
}

/// True when `path` looks like a recording (an `.mcap` file or a directory
/// with one).
pub fn is_recording(path: &Path) -> bool {
    files_of(path).is_ok_and(|f| !f.is_empty())
}

/// The MCAP files of `path`, in order.
pub fn files_of(path: &Path) -> Result<Vec<PathBuf>, RecorderError> {
    if path.is_dir() {
        let rd = std::fs::read_dir(path).map_err(|source| RecorderError::Io {
            what: "reading",
            path: path.display().to_string(),
            source,
        })?;
        let mut files: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        files.sort();
        Ok(files)
    } else if path.extension().is_some_and(|x| x == "mcap") && path.is_file() {
        Ok(vec![path.to_path_buf()])
    } else {
        Err(RecorderError::NotARecording {
            path: path.display().to_string(),
            why: "neither an .mcap file nor a directory".into(),
        })
    }
}

impl Recording {
    /// Read every file of `path`.
    pub fn open(path: &Path) -> Result<Recording, RecorderError> {
        let files = files_of(path)?;
        if files.is_empty() {
            return Err(RecorderError::NotARecording {
                path: path.display().to_string(),
                why: "no .mcap file in it".into(),
            });
        }
        let mut rec = Recording::default();
        for f in files {
            rec.read_file(&f)?;
            rec.files.push(f);
        }
        Ok(rec)
    }

    fn read_file(&mut self, path: &Path) -> Result<(), RecorderError> {
        let buf = std::fs::read(path).map_err(|source| RecorderError::Io {
            what: "reading",
            path: path.display().to_string(),
            source,
        })?;
        let mut channels: BTreeMap<u16, String> = BTreeMap::new();
        let reader = mcap::read::ChunkFlattener::new_with_options(
            &buf,
            mcap::read::Options::IgnoreEndMagic.into(),
        )
        .map_err(|source| RecorderError::Mcap {
            path: path.display().to_string(),
            source,
        })?;
        let mut footer = false;
        for record in reader {
            match record {
                Ok(Record::Channel(c)) => {
                    channels.insert(c.id, c.topic.clone());
                }
                Ok(Record::Message { header, data }) => {
                    let topic = channels
                        .get(&header.channel_id)
                        .cloned()
                        .unwrap_or_else(|| format!("channel-{}", header.channel_id));
                    let value = serde_json::from_slice(&data).unwrap_or(Value::Null);
                    self.topics.entry(topic).or_default().push(Message {
                        log_time_ns: header.log_time,
                        value,
                    });
                }
                Ok(Record::Metadata(m)) => {
                    self.metadata.insert(m.name, m.metadata);
                }
                Ok(Record::Footer(_)) => footer = true,
                Ok(_) => {}
                Err(e) => {
                    self.truncated.push((path.to_path_buf(), e.to_string()));
                    return Ok(());
                }
            }
        }
        if !footer {
            self.truncated.push((
                path.to_path_buf(),
                "no footer (the recorder was killed)".into(),
            ));
        }
        Ok(())
    }

    /// The messages of `topic` (empty if it was not recorded).
    pub fn messages(&self, topic: &str) -> &[Message] {
        self.topics.get(topic).map_or(&[], Vec::as_slice)
    }

    /// The messages of `topic` decoded as `T` (the payload's fields), with
    /// their headers; messages that do not decode are skipped.
    pub fn decode<T: DeserializeOwned>(&self, topic: &str) -> Vec<(FrameHeader, T)> {
        self.messages(topic)
            .iter()
            .filter_map(|m| {
                serde_json::from_value::<T>(m.value.clone())
                    .ok()
                    .map(|v| (m.header(), v))
            })
            .collect()
    }

    /// Names of the processes with a recorded status topic.
    pub fn status_names(&self) -> Vec<String> {
        self.topics
            .keys()
            .filter_map(|t| t.strip_prefix("status/").map(String::from))
            .collect()
    }

    /// Sequence gaps per topic, recomputed from the messages (a repeated
    /// number is a repeat, a smaller one a restarted producer: neither is a
    /// gap).
    pub fn gaps(&self) -> BTreeMap<String, u64> {
        self.topics
            .iter()
            .map(|(t, ms)| {
                let mut last: Option<u64> = None;
                let mut gaps = 0;
                for m in ms {
                    let s = m.header().seq;
                    if let Some(l) = last {
                        if s > l {
                            gaps += s - l - 1;
                        }
                    }
                    last = Some(s);
                }
                (t.clone(), gaps)
            })
            .collect()
    }
}
