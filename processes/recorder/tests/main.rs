//! The reader of recordings against files written by the recorder's own
//! writer, without a graph: a cleanly closed file always reads whole (never
//! as truncated), whatever its chunks, sizes and compression; a file cut
//! anywhere reads up to its last complete chunk and says it was cut; a file
//! still being written reads up to its last closed chunk and says it is in
//! progress, not killed; the files of a restarted recorder read as one
//! recording, in the order of their numbers, a sample both had once.

use std::collections::BTreeMap;
use std::path::Path;

use hexacue_recorder::read::{FileEnd, Recording};
use hexacue_recorder::writer::{Compression, RecordingWriter};
use hexacue_test_support::TempDir;
use serde_json::json;

/// xorshift64: the same files on every run.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

fn meta(name: &str, key: &str, value: String) -> BTreeMap<String, BTreeMap<String, String>> {
    BTreeMap::from([(name.to_string(), BTreeMap::from([(key.to_string(), value)]))])
}

/// A message shaped like the recorder's: header fields, then a payload of
/// `len` characters, half of them repeating (so zstd has work to do).
fn message(r: &mut Rng, seq: u64, len: usize) -> Vec<u8> {
    let text: String = (0..len)
        .map(|_| {
            if r.below(2) == 0 {
                char::from(b'a' + r.below(26) as u8)
            } else {
                'q'
            }
        })
        .collect();
    serde_json::to_vec(&json!({
        "seq": seq,
        "origin_time_ns": 1_000 + seq,
        "publish_time_ns": 2_000 + seq,
        "text": text,
    }))
    .expect("json")
}

/// Write a random file at `path`; returns the messages per topic and, after
/// every flush, the file's size and the messages written so far.
fn write_random(
    path: &Path,
    seed: u64,
    finish: bool,
) -> (BTreeMap<String, usize>, Vec<(u64, usize)>) {
    let mut r = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let compression = if r.below(4) == 0 {
        Compression::None
    } else {
        Compression::Zstd
    };
    let mut w = RecordingWriter::create(
        path,
        compression,
        &meta("hexacue", "config", "x".repeat(r.below(4000) as usize)),
    )
    .expect("create");
    let topics = 1 + r.below(10) as usize;
    let mut channels = Vec::new();
    let n = r.below(6000);
    // Up to 5 kB per message in one file of three: chunks of up to a few
    // hundred kB, compressed beyond the reader's 64 kB read size.
    let max_len = if r.below(3) == 0 { 5000 } else { 600 };
    let flush_every = 1 + r.below(400);
    let mut counts = BTreeMap::new();
    let mut flushed = Vec::new();
    let mut written = 0;
    for k in 0..n {
        // Channels appear as the file goes on, as status topics do.
        if channels.len() < topics && (channels.is_empty() || r.below(50) == 0) {
            let i = channels.len();
            let ch = w
                .channel(
                    &format!("topic{i}"),
                    &format!("schema{}", i % 3),
                    &json!({"type": "object"}),
                )
                .expect("channel");
            channels.push(ch);
        }
        let i = r.below(channels.len() as u64) as usize;
        let len = r.below(max_len) as usize;
        let data = message(&mut r, k, len);
        w.write(channels[i], k, 3_000 + k, 3_000 + k, &data)
            .expect("write");
        *counts.entry(format!("topic{i}")).or_insert(0) += 1;
        written += 1;
        if r.below(flush_every) == 0 {
            w.flush().expect("flush");
            flushed.push((std::fs::metadata(path).expect("size").len(), written));
        }
    }
    if finish {
        w.finish(&meta("hexacue.recorder", "n", n.to_string()))
            .expect("finish");
    } else {
        w.flush().expect("flush");
        flushed.push((std::fs::metadata(path).expect("size").len(), written));
        kill(w);
    }
    (counts, flushed)
}

/// Leave the file as a killed recorder would after its last flush: the
/// bytes on disk now, without the summary that dropping the writer adds.
fn kill(w: RecordingWriter) {
    let path = w.path().to_path_buf();
    let bytes = std::fs::read(&path).expect("the file so far");
    drop(w);
    std::fs::write(&path, bytes).expect("the killed file");
}

fn counts(rec: &Recording) -> BTreeMap<String, usize> {
    rec.topics
        .iter()
        .map(|(t, m)| (t.clone(), m.len()))
        .collect()
}

#[test]
fn a_cleanly_closed_file_always_reads_whole() {
    let dir = TempDir::new("rdwhole");
    for seed in 0..60 {
        let path = dir.path().join(format!("f{seed}.mcap"));
        let (want, _) = write_random(&path, seed, true);
        let rec = Recording::open(&path).expect("read");
        assert!(rec.truncated.is_empty(), "seed {seed}: {:?}", rec.truncated);
        assert!(
            rec.in_progress.is_empty(),
            "seed {seed}: {:?}",
            rec.in_progress
        );
        assert_eq!(rec.per_file[0].end, FileEnd::Complete, "seed {seed}");
        assert_eq!(counts(&rec), want, "seed {seed}");
        assert!(rec.metadata.contains_key("hexacue.recorder"), "seed {seed}");
        std::fs::remove_file(&path).expect("remove");
    }
}

#[test]
fn a_cut_file_reads_up_to_its_last_complete_chunk_and_says_it_was_cut() {
    let dir = TempDir::new("rdcut");
    let path = dir.path().join("whole.mcap");
    let cut = dir.path().join("cut.mcap");
    // A file of many chunks (not closed: as a killed recorder leaves it).
    let mut seed = 7;
    let (want, flushed) = loop {
        let (want, flushed) = write_random(&path, seed, false);
        if flushed.len() >= 8 {
            break (want, flushed);
        }
        std::fs::remove_file(&path).expect("remove");
        seed += 1;
    };
    let bytes = std::fs::read(&path).expect("read");
    let total: usize = want.values().sum();
    let rec = Recording::open(&path).expect("read the unclosed file");
    assert_eq!(counts(&rec), want, "every closed chunk");
    assert!(rec.in_progress.is_empty(), "{:?}", rec.in_progress);
    assert_eq!(rec.truncated.len(), 1, "no footer: {:?}", rec.truncated);
    // Cut at offsets all over the file: every chunk that ends before the
    // cut is read (its message indexes may be cut), none after it.
    let step = (bytes.len() / 150).max(1);
    for len in (8..bytes.len()).step_by(step) {
        std::fs::write(&cut, &bytes[..len]).expect("write the cut copy");
        let rec = Recording::open(&cut).expect("read the cut copy");
        let got: usize = rec.topics.values().map(Vec::len).sum();
        let at_least = flushed
            .iter()
            .filter(|(size, _)| *size as usize <= len)
            .map(|f| f.1)
            .max()
            .unwrap_or(0);
        let at_most = flushed
            .iter()
            .filter(|(size, _)| *size as usize >= len)
            .map(|f| f.1)
            .min()
            .unwrap_or(total);
        assert!(
            (at_least..=at_most).contains(&got),
            "cut at {len}: {got} messages, expected {at_least}..={at_most}"
        );
        assert_eq!(rec.truncated.len(), 1, "cut at {len}: {:?}", rec.truncated);
        assert!(rec.in_progress.is_empty(), "cut at {len}");
    }
}

#[test]
fn a_file_still_being_written_reads_as_in_progress_not_as_killed() {
    let dir = TempDir::new("rdlive");
    let path = dir.path().join("recording-000.mcap");
    let mut r = Rng(11);
    let mut w =
        RecordingWriter::create(&path, Compression::Zstd, &BTreeMap::new()).expect("create");
    let ch = w
        .channel("driver_input", "hexacue.DriverInput", &json!({}))
        .expect("channel");
    for k in 0..100 {
        w.write(ch, k, k, k, &message(&mut r, k, 200))
            .expect("write");
    }
    w.flush().expect("flush");
    // A chunk in progress, large enough that part of it (with the writer's
    // placeholder header) is already in the file.
    for k in 100..3000 {
        w.write(ch, k, k, k, &message(&mut r, k, 200))
            .expect("write");
    }
    let rec = Recording::open(&path).expect("read the live file");
    assert!(rec.truncated.is_empty(), "{:?}", rec.truncated);
    assert_eq!(rec.in_progress.len(), 1, "{:?}", rec.per_file);
    let who = &rec.in_progress[0].1;
    assert!(who.contains(&std::process::id().to_string()), "{who}");
    assert_eq!(rec.messages("driver_input").len(), 100, "the closed chunk");
    // Closed, the same file reads whole.
    w.finish(&BTreeMap::new()).expect("finish");
    let rec = Recording::open(&path).expect("read the closed file");
    assert!(rec.truncated.is_empty() && rec.in_progress.is_empty());
    assert_eq!(rec.messages("driver_input").len(), 3000);
}

#[test]
fn the_files_of_a_restarted_recorder_read_as_one_recording_in_number_order() {
    let dir = TempDir::new("rdrestart");
    let mut r = Rng(5);
    // Numbers beyond three digits sort by number, not by name.
    for (n, first) in [(1000u64, 300u64), (9, 100), (10, 200), (0, 0)] {
        let path = dir.path().join(format!("recording-{n:03}.mcap"));
        let mut w =
            RecordingWriter::create(&path, Compression::Zstd, &BTreeMap::new()).expect("create");
        let frames = w
            .channel("driver_input", "hexacue.DriverInput", &json!({}))
            .expect("channel");
        let status = w
            .channel("status/input", "hexacue.ProcessStatus", &json!({}))
            .expect("channel");
        // The status sample a restarted recorder gets as history: the
        // last one the previous recorder wrote.
        let s = if first == 0 { 0 } else { first - 1 };
        w.write(status, s, s, s, &message(&mut Rng(s + 1), s, 20))
            .expect("write");
        for k in first..first + 100 {
            w.write(frames, k, k, k, &message(&mut r, k, 50))
                .expect("write");
        }
        w.write(
            status,
            first + 99,
            0,
            0,
            &message(&mut Rng(first + 100), first + 99, 20),
        )
        .expect("write");
        if n == 0 {
            // The first recorder was killed: no summary.
            w.flush().expect("flush");
            kill(w);
        } else {
            w.finish(&meta("hexacue.recorder", "file", n.to_string()))
                .expect("finish");
        }
    }
    let rec = Recording::open(dir.path()).expect("the run");
    let names: Vec<String> = rec
        .files
        .iter()
        .map(|f| f.file_name().expect("name").to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "recording-000.mcap",
            "recording-009.mcap",
            "recording-010.mcap",
            "recording-1000.mcap"
        ]
    );
    let seqs: Vec<u64> = rec
        .messages("driver_input")
        .iter()
        .map(|m| m.header().seq)
        .collect();
    assert_eq!(seqs, (0..400).collect::<Vec<u64>>());
    assert_eq!(rec.gaps()["driver_input"], 0);
    assert_eq!(rec.truncated.len(), 1);
    assert!(rec.truncated[0].0.ends_with("recording-000.mcap"));
    // Each file's last status sample came again as the next one's history.
    let status: Vec<u64> = rec
        .messages("status/input")
        .iter()
        .map(|m| m.header().seq)
        .collect();
    assert_eq!(status, [0, 99, 199, 299, 399], "{:?}", rec.per_file);
    assert_eq!(
        rec.per_file
            .iter()
            .map(|f| f.duplicates)
            .collect::<Vec<_>>(),
        [0, 1, 1, 1]
    );
    assert_eq!(rec.metadata["hexacue.recorder"]["file"], "1000");
    assert_eq!(rec.per_file[2].metadata["hexacue.recorder"]["file"], "10");
}
