//! A recording back into memory: a run directory (`runs/<timestamp>/`,
//! every `recording-NNN.mcap` in order, one per recorder start) or one
//! `.mcap` file. Files are read linearly, chunk by chunk, without needing
//! their summary, so the file of a killed recorder reads up to its last
//! complete chunk.
//!
//! How each file ended is told apart ([`FileEnd`]):
//!
//! - **complete**: footer and summary, written by a clean stop;
//! - **truncated**: no footer, perhaps a cut last chunk, and no process has
//!   it open for writing any more: a killed recorder (or a copy cut short);
//! - **in progress**: a process still has it open for writing (a recorder
//!   of a run that has not ended): what is on disk is every chunk closed so
//!   far and the chunk being written, whose header still holds the
//!   writer's placeholders until it is closed; that is not a damaged file
//!   and is not reported as one. A file that grows while it is read (its
//!   writer just finished, or one this process cannot see in `/proc`) is
//!   read again.
//!
//! A restarted recorder writes the next `recording-NNN.mcap` of the same
//! run directory; the files read as one recording in the order of their
//! numbers. A sample recorded by two recorders (a status topic's last
//! sample, delivered again to a restarted recorder as its history) is kept
//! once.

use std::collections::{BTreeMap, HashSet};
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

/// How a file of a recording ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FileEnd {
    /// Footer and summary: closed cleanly.
    Complete,
    /// No footer and no writer any more (a killed recorder): read up to
    /// its last complete chunk; what the reader said.
    Truncated(String),
    /// Still being written: read up to its last complete chunk; who writes
    /// it, as far as can be seen.
    InProgress(String),
}

/// What one file contributed to a recording.
#[derive(Debug, Clone)]
pub struct FileRead {
    /// The file.
    pub path: PathBuf,
    /// How it ended.
    pub end: FileEnd,
    /// Its metadata records by name (the last one of a name wins).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages read from it per topic (after dropping the samples an
    /// earlier file of the recording already had).
    pub messages: BTreeMap<String, usize>,
    /// Samples dropped because an earlier file had them.
    pub duplicates: usize,
}

/// A whole recording.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The files read, in order.
    pub files: Vec<PathBuf>,
    /// Files that ended without a summary or mid-record and that no
    /// process writes any more (a killed recorder), with what the reader
    /// said.
    pub truncated: Vec<(PathBuf, String)>,
    /// Files still being written when they were read (a run that has not
    /// ended), with who writes them: read up to their last complete chunk.
    pub in_progress: Vec<(PathBuf, String)>,
    /// Each file, in order: how it ended, its metadata, its messages.
    pub per_file: Vec<FileRead>,
    /// Metadata records by name (the last one of a name wins; `hexacue`,
    /// `hexacue.config`, `hexacue.recorder`); per file in
    /// [`per_file`](Self::per_file).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages by topic, in file order.
    pub topics: BTreeMap<String, Vec<Message>>,
}

/// True when `path` looks like a recording (an `.mcap` file or a directory
/// with one).
pub fn is_recording(path: &Path) -> bool {
    files_of(path).is_ok_and(|f| !f.is_empty())
}

/// The number of a `recording-NNN.mcap` file name (`None` for any other
/// name: those sort after the numbered ones, by name).
fn file_number(p: &Path) -> Option<u64> {
    p.file_stem()?
        .to_str()?
        .strip_prefix("recording-")?
        .parse()
        .ok()
}

/// The MCAP files of `path`, in order: `recording-NNN.mcap` by number (a
/// recorder start each), then any other `.mcap` file by name.
pub fn files_of(path: &Path) -> Result<Vec<PathBuf>, RecorderError> {
    if path.is_dir() {
        let rd = std::fs::read_dir(path).map_err(|source| RecorderError::Io {
            what: "reading",
            path: path.display().to_string(),
            source,
        })?;
        let mut files: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap") && p.is_file())
            .collect();
        files.sort_by(|a, b| {
            let key = |p: &Path| (file_number(p).unwrap_or(u64::MAX), p.to_path_buf());
            key(a).cmp(&key(b))
        });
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

/// The processes that have `path` open for writing (from `/proc/*/fd` and
/// `fdinfo`; empty where `/proc` is not there or not readable).
pub fn writers_of(path: &Path) -> Vec<u32> {
    let Ok(target) = std::fs::canonicalize(path) else {
        return Vec::new();
    };
    let Ok(procs) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut pids = Vec::new();
    for e in procs.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(fds) = std::fs::read_dir(e.path().join("fd")) else {
            continue;
        };
        for fd in fds.flatten() {
            if std::fs::read_link(fd.path()).is_ok_and(|l| l == target) {
                let info = e.path().join("fdinfo").join(fd.file_name());
                let flags = std::fs::read_to_string(info).ok().and_then(|t| {
                    t.lines()
                        .find_map(|l| l.strip_prefix("flags:"))
                        .and_then(|v| u32::from_str_radix(v.trim(), 8).ok())
                });
                // O_WRONLY = 1, O_RDWR = 2 (an unreadable fdinfo counts
                // as a writer: better "in progress" than "killed").
                if flags.is_none_or(|f| f & 0o3 != 0) && !pids.contains(&pid) {
                    pids.push(pid);
                }
            }
        }
    }
    pids
}

/// One pass over the bytes of a file.
#[derive(Debug, Default)]
struct Parsed {
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    messages: Vec<(String, Message)>,
    /// Why it is not complete (`None`: footer seen, no error).
    incomplete: Option<String>,
}

fn parse(buf: &[u8]) -> Result<Parsed, mcap::McapError> {
    let mut out = Parsed::default();
    let mut channels: BTreeMap<u16, String> = BTreeMap::new();
    let reader = mcap::read::ChunkFlattener::new_with_options(
        buf,
        mcap::read::Options::IgnoreEndMagic.into(),
    )?;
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
                out.messages.push((
                    topic,
                    Message {
                        log_time_ns: header.log_time,
                        value,
                    },
                ));
            }
            Ok(Record::Metadata(m)) => {
                out.metadata.insert(m.name, m.metadata);
            }
            Ok(Record::Footer(_)) => footer = true,
            Ok(_) => {}
            Err(e) => {
                out.incomplete = Some(match e {
                    // What a chunk whose header still holds the writer's
                    // placeholders (lengths of all ones) reads as.
                    mcap::McapError::UnexpectedEoc
                    | mcap::McapError::BadChunkLength { .. }
                    | mcap::McapError::ChunkTooLarge(_) => {
                        format!("its last chunk was not closed ({e})")
                    }
                    e => e.to_string(),
                });
                return Ok(out);
            }
        }
    }
    if !footer {
        out.incomplete = Some("no footer".into());
    }
    Ok(out)
}

/// How often a file that changes while it is read is read again.
const READ_ATTEMPTS: usize = 3;

/// Read one file; tell how it ended.
fn read_one(path: &Path) -> Result<(Parsed, FileEnd), RecorderError> {
    let mut attempt = 0;
    loop {
        attempt += 1;
        let buf = std::fs::read(path).map_err(|source| RecorderError::Io {
            what: "reading",
            path: path.display().to_string(),
            source,
        })?;
        let parsed = parse(&buf).map_err(|source| RecorderError::Mcap {
            path: path.display().to_string(),
            source,
        })?;
        let Some(why) = parsed.incomplete.clone() else {
            return Ok((parsed, FileEnd::Complete));
        };
        let writers = writers_of(path);
        if !writers.is_empty() {
            let pids: Vec<String> = writers.iter().map(u32::to_string).collect();
            let who = format!(
                "still being written by process {} (a recording in progress)",
                pids.join(", ")
            );
            return Ok((parsed, FileEnd::InProgress(who)));
        }
        let grew = std::fs::metadata(path).is_ok_and(|m| m.len() != buf.len() as u64);
        if grew {
            if attempt < READ_ATTEMPTS {
                // Its writer may just have finished: read it again, whole.
                std::thread::sleep(std::time::Duration::from_millis(100));
                continue;
            }
            return Ok((
                parsed,
                FileEnd::InProgress("still growing while read (a recording in progress)".into()),
            ));
        }
        let why = if why == "no footer" {
            "no footer: the recorder was killed".to_string()
        } else {
            format!("{why}; no footer: the recorder was killed")
        };
        return Ok((parsed, FileEnd::Truncated(why)));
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
        let mut seen: HashSet<(String, u64, u64)> = HashSet::new();
        for f in files {
            rec.add_file(&f, &mut seen)?;
        }
        Ok(rec)
    }

    fn add_file(
        &mut self,
        path: &Path,
        seen: &mut HashSet<(String, u64, u64)>,
    ) -> Result<(), RecorderError> {
        let (parsed, end) = read_one(path)?;
        let mut mine: HashSet<(String, u64, u64)> = HashSet::new();
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        let mut duplicates = 0;
        for (topic, m) in parsed.messages {
            let h = m.header();
            let key = (topic, h.seq, h.publish_time_ns);
            if seen.contains(&key) {
                duplicates += 1;
                continue;
            }
            *counts.entry(key.0.clone()).or_default() += 1;
            self.topics.entry(key.0.clone()).or_default().push(m);
            mine.insert(key);
        }
        seen.extend(mine);
        for (name, map) in &parsed.metadata {
            self.metadata.insert(name.clone(), map.clone());
        }
        match &end {
            FileEnd::Complete => {}
            FileEnd::Truncated(why) => self.truncated.push((path.to_path_buf(), why.clone())),
            FileEnd::InProgress(why) => self.in_progress.push((path.to_path_buf(), why.clone())),
        }
        self.per_file.push(FileRead {
            path: path.to_path_buf(),
            end,
            metadata: parsed.metadata,
            messages: counts,
            duplicates,
        });
        self.files.push(path.to_path_buf());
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
