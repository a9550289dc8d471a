//! The recorder process (`hexacue node recorder`): subscribes to every topic
//! of the graph with monitor buffers (64 samples, no listener: it wakes no
//! one and no one waits for it), drains them every `--poll-ms` and writes
//! one MCAP file per start into the run directory (`recording-000.mcap`, a
//! restarted recorder goes on in `recording-001.mcap`, …). Status topics are
//! discovered as processes appear. It counts sequence gaps per topic (in
//! its status: `frames_lost`; per topic in the file's `hexacue.recorder`
//! metadata and in the log at the end).
//!
//! It is not in the frame path: normal scheduling, no CPU pinning, no
//! allocation constraints; a buffer of 64 samples holds 1.28 s of frames.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use hexacue_common::config::Config;
use hexacue_common::wire::{
    DriverInput, FrameHeader, GraphEvent, InputSourceState, LegCommand, ParamChange,
    PlatformCommand, ProcessState, ProcessStatus, ServoFeedback, StageKind, Topic, VehicleMotion,
    WashoutTuning,
};
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{FrameSubscriber, MONITOR_BUFFER};
use hexacue_runtime::process::{start, ProcessArgs, Started};
use hexacue_runtime::time::{monotonic_ns, FrameClock};
use serde_json::Value;

use crate::schema::schema_of;
use crate::topics::{event_json, frame_json, param_change_json, status_json, status_topic};
use crate::writer::{Compression, RecordingWriter, TopicCounts};

/// Options of `hexacue node recorder`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NodeArgs {
    /// Options every process takes.
    #[command(flatten)]
    pub process: ProcessArgs,
    /// Run directory: files go in as recording-000.mcap, recording-001.mcap
    /// (after a restart), … (default: `runs/<UTC date-time>`).
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
    /// Close and write out a chunk at least this often, ms (1–1000).
    #[arg(long, default_value_t = 500, value_name = "MS",
          value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub flush_ms: u64,
    /// Chunk compression.
    #[arg(long, value_enum, default_value_t = Compression::Zstd)]
    pub compression: Compression,
    /// Drain the topics this often, ms (1–200).
    #[arg(long, default_value_t = 10, value_name = "MS",
          value_parser = clap::value_parser!(u64).range(1..=200))]
    pub poll_ms: u64,
}

/// One recorded topic: its subscriber and how a sample becomes JSON.
struct Tap<T: Topic> {
    topic: String,
    sub: FrameSubscriber<T>,
    to_json: fn(&FrameHeader, &T) -> Value,
    schema_name: String,
    channel: Option<u16>,
    last_seq: Option<u64>,
    counts: TopicCounts,
    pending: Vec<(FrameHeader, T)>,
}

impl<T: Topic> Tap<T> {
    fn new(
        graph: &Graph,
        topic: &str,
        history: usize,
        to_json: fn(&FrameHeader, &T) -> Value,
    ) -> Result<Self> {
        let short = std::any::type_name::<T>()
            .rsplit("::")
            .next()
            .unwrap_or("Message");
        Ok(Tap {
            topic: topic.to_string(),
            sub: FrameSubscriber::create_named(graph, topic, history, MONITOR_BUFFER, None)?,
            to_json,
            schema_name: format!("hexacue.{short}"),
            channel: None,
            last_seq: None,
            counts: TopicCounts::default(),
            pending: Vec::new(),
        })
    }
}

/// What every tap does, whatever its type.
trait Drain {
    fn drain(&mut self, out: &mut RecordingWriter, offset_ns: i64) -> Result<usize>;
    fn topic(&self) -> &str;
    fn counts(&self) -> TopicCounts;
}

impl<T: Topic> Drain for Tap<T> {
    fn drain(&mut self, out: &mut RecordingWriter, offset_ns: i64) -> Result<usize> {
        let pending = &mut self.pending;
        self.sub.drain(|f| pending.push((f.header, f.value)))?;
        if self.pending.is_empty() {
            return Ok(0);
        }
        let channel = match self.channel {
            Some(c) => c,
            None => {
                let example = (self.to_json)(&FrameHeader::default(), &T::default());
                let c = out.channel(
                    &self.topic,
                    &self.schema_name,
                    &schema_of(&self.schema_name, &example),
                )?;
                self.channel = Some(c);
                c
            }
        };
        let n = self.pending.len();
        for (h, v) in self.pending.drain(..) {
            if let Some(last) = self.last_seq {
                if h.seq > last {
                    self.counts.gaps += h.seq - last - 1;
                }
            }
            self.last_seq = Some(h.seq);
            let data = serde_json::to_vec(&(self.to_json)(&h, &v))?;
            let t = unix_ns(h.publish_time_ns, offset_ns);
            out.write(channel, h.seq, t, t, &data)?;
            self.counts.messages += 1;
        }
        Ok(n)
    }

    fn topic(&self) -> &str {
        &self.topic
    }

    fn counts(&self) -> TopicCounts {
        self.counts
    }
}

fn unix_ns(monotonic_ns: u64, offset_ns: i64) -> u64 {
    (monotonic_ns as i64).saturating_add(offset_ns).max(0) as u64
}

/// CLOCK_REALTIME − CLOCK_MONOTONIC now, ns.
pub fn realtime_offset_ns() -> i64 {
    let real = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64);
    real - monotonic_ns() as i64
}

/// `YYYYMMDD-HHMMSS` (UTC) of a Unix time in seconds: the default run
/// directory name.
pub fn utc_stamp(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    // Howard Hinnant's civil-from-days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        secs / 3600,
        secs % 3600 / 60,
        secs % 60
    )
}

/// `runs/<UTC date-time>` for now.
pub fn default_run_dir() -> PathBuf {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    PathBuf::from("runs").join(utc_stamp(now))
}

/// The first `recording-NNN.mcap` of `dir` that does not exist yet.
pub fn next_file(dir: &Path) -> PathBuf {
    (0..10_000)
        .map(|i| dir.join(format!("recording-{i:03}.mcap")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| dir.join("recording-overflow.mcap"))
}

/// The recorder process.
pub struct RecorderNode {
    started: Started,
    writer: Option<RecordingWriter>,
    taps: Vec<Box<dyn Drain>>,
    statuses: Vec<String>,
    clock: FrameClock,
    offset_ns: i64,
    flush_ns: u64,
    last_flush_ns: u64,
    last_discovery_ns: u64,
    received: u64,
}

impl std::fmt::Debug for RecorderNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecorderNode")
            .field("writer", &self.writer)
            .field("statuses", &self.statuses)
            .finish()
    }
}

impl RecorderNode {
    /// Join the graph, open the file and the fixed topics (the process is
    /// then `ready`).
    pub fn new(cfg: Config, args: &NodeArgs) -> Result<Self> {
        let dir = args.dir.clone().unwrap_or_else(default_run_dir);
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("creating the run directory {}", dir.display()))?;
        let path = next_file(&dir);
        let config_toml = cfg.to_toml_string();
        let mut started = start(cfg, &args.process, StageKind::Recorder)?;
        let offset_ns = realtime_offset_ns();
        let mut meta = BTreeMap::new();
        meta.insert(
            "hexacue".to_string(),
            BTreeMap::from([
                ("prefix".to_string(), started.graph.prefix().to_string()),
                ("recorder".to_string(), started.graph.name().to_string()),
                ("file".to_string(), path.display().to_string()),
                ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                (
                    "realtime_minus_monotonic_ns".to_string(),
                    offset_ns.to_string(),
                ),
            ]),
        );
        meta.insert(
            "hexacue.config".to_string(),
            BTreeMap::from([("toml".to_string(), config_toml)]),
        );
        let writer = RecordingWriter::create(&path, args.compression, &meta)?;
        let g = &started.graph;
        let taps: Vec<Box<dyn Drain>> = vec![
            Box::new(Tap::<DriverInput>::new(
                g,
                DriverInput::SERVICE,
                0,
                frame_json,
            )?),
            Box::new(Tap::<VehicleMotion>::new(
                g,
                VehicleMotion::SERVICE,
                0,
                frame_json,
            )?),
            Box::new(Tap::<InputSourceState>::new(
                g,
                InputSourceState::SERVICE,
                1,
                frame_json,
            )?),
            Box::new(Tap::<PlatformCommand>::new(
                g,
                PlatformCommand::SERVICE,
                0,
                frame_json,
            )?),
            Box::new(Tap::<WashoutTuning>::new(
                g,
                WashoutTuning::SERVICE,
                0,
                frame_json,
            )?),
            Box::new(Tap::<LegCommand>::new(
                g,
                LegCommand::SERVICE,
                0,
                frame_json,
            )?),
            Box::new(Tap::<ServoFeedback>::new(
                g,
                ServoFeedback::SERVICE,
                0,
                frame_json,
            )?),
            Box::new(Tap::<ParamChange>::new(
                g,
                ParamChange::SERVICE,
                1,
                param_change_json,
            )?),
            Box::new(Tap::<GraphEvent>::new(
                g,
                GraphEvent::SERVICE,
                1,
                event_json,
            )?),
        ];
        let now = monotonic_ns();
        let poll_ns = args.poll_ms * 1_000_000;
        tracing::info!(file = %path.display(), "recording");
        started.ready()?;
        let mut node = RecorderNode {
            writer: Some(writer),
            taps,
            statuses: Vec::new(),
            clock: FrameClock::new(now + poll_ns, poll_ns),
            offset_ns,
            flush_ns: args.flush_ms * 1_000_000,
            last_flush_ns: now,
            last_discovery_ns: 0,
            received: 0,
            started,
        };
        node.discover()?;
        Ok(node)
    }

    /// The file being written.
    pub fn path(&self) -> Option<&Path> {
        self.writer.as_ref().map(RecordingWriter::path)
    }

    /// Subscribe to the status topics of processes that appeared.
    fn discover(&mut self) -> Result<()> {
        self.last_discovery_ns = monotonic_ns();
        for name in self.started.graph.status_topic_names()? {
            if !self.statuses.contains(&name) {
                let topic = status_topic(&name);
                self.taps.push(Box::new(Tap::<ProcessStatus>::new(
                    &self.started.graph,
                    &topic,
                    1,
                    status_json,
                )?));
                self.statuses.push(name);
            }
        }
        Ok(())
    }

    /// One wake-up: drain every topic into the file, flush a chunk when
    /// due, look for new processes once a second, report.
    pub fn frame(&mut self) -> Result<()> {
        let _ = self.clock.wait();
        self.drain()?;
        let now = monotonic_ns();
        if now.saturating_sub(self.last_flush_ns) >= self.flush_ns {
            if let Some(w) = self.writer.as_mut() {
                w.flush()?;
            }
            self.last_flush_ns = now;
        }
        if now.saturating_sub(self.last_discovery_ns) >= 1_000_000_000 {
            self.discover()?;
        }
        let gaps: u64 = self.taps.iter().map(|t| t.counts().gaps).sum();
        let s = self.started.status.status_mut();
        s.frames_in = self.received;
        s.frames_out = self.writer.as_ref().map_or(0, RecordingWriter::written);
        s.frames_lost = gaps;
        if self.received > 0 {
            self.started.status.set_state(ProcessState::Running);
        }
        self.started.status.frame_done()?;
        Ok(())
    }

    fn drain(&mut self) -> Result<()> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        for t in &mut self.taps {
            self.received += t.drain(w, self.offset_ns)? as u64;
        }
        Ok(())
    }

    /// Messages and gaps per topic so far.
    pub fn counts(&self) -> BTreeMap<String, TopicCounts> {
        self.taps
            .iter()
            .map(|t| (t.topic().to_string(), t.counts()))
            .collect()
    }

    /// Drain what is left, write the summary and close the file.
    pub fn finish(&mut self) -> Result<()> {
        self.drain()?;
        let counts = self.counts();
        let Some(w) = self.writer.take() else {
            return Ok(());
        };
        let path = w.path().to_path_buf();
        let stats: BTreeMap<String, String> = counts
            .iter()
            .map(|(t, c)| (t.clone(), serde_json::to_string(c).unwrap_or_default()))
            .collect();
        let meta = BTreeMap::from([("hexacue.recorder".to_string(), stats)]);
        w.finish(&meta)?;
        let gaps: u64 = counts.values().map(|c| c.gaps).sum();
        let messages: u64 = counts.values().map(|c| c.messages).sum();
        for (t, c) in counts.iter().filter(|(_, c)| c.gaps > 0) {
            tracing::warn!(topic = %t, gaps = c.gaps, "sequence gaps");
        }
        tracing::info!(file = %path.display(), messages, gaps, "recording closed");
        Ok(())
    }

    /// Run until a termination request, then close the file.
    pub fn run(mut self) -> Result<()> {
        while !self.started.stop_requested() {
            self.frame()?;
        }
        self.finish()?;
        self.started.stopping();
        Ok(())
    }
}

/// `hexacue node recorder`.
pub fn run(cfg: Config, args: &NodeArgs) -> Result<()> {
    RecorderNode::new(cfg, args)?.run()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamps_are_calendar_dates() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        // 2024-02-29 12:34:56 UTC.
        assert_eq!(utc_stamp(1_709_210_096), "20240229-123456");
        assert_eq!(utc_stamp(951_782_400), "20000229-000000");
    }
}
