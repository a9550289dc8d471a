//! An MCAP reader written from the format specification alone (records of
//! opcode u8 + length u64 LE + content; chunks of zstd-compressed or plain
//! records), sharing no code with the recorder or the `mcap` crate: what
//! "reads back with an independent reader" means in the recorder tests. It
//! reads up to the last complete record, so it also reads the file of a
//! killed recorder.

use std::collections::BTreeMap;

/// What a file holds, as this reader sees it.
#[derive(Debug, Default)]
pub struct SpecRead {
    /// Channel id → topic.
    pub topics: BTreeMap<u16, String>,
    /// Topic → messages (sequence, log time, JSON data).
    pub messages: BTreeMap<String, Vec<(u32, u64, Vec<u8>)>>,
    /// Chunks read.
    pub chunks: usize,
    /// A footer record was seen (the file was closed cleanly).
    pub footer: bool,
    /// Bytes at the end that did not make a complete record.
    pub trailing: usize,
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn u16le(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}
fn u32le(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}
fn u64le(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}
/// A string: u32 length then bytes; returns it and the offset after it.
fn string(b: &[u8], at: usize) -> Option<(String, usize)> {
    let n = u32le(b, at)? as usize;
    let s = b.get(at + 4..at + 4 + n)?;
    Some((String::from_utf8_lossy(s).into_owned(), at + 4 + n))
}

/// Read a whole file's bytes.
pub fn read(bytes: &[u8]) -> SpecRead {
    assert_eq!(&bytes[..8], MAGIC, "not an MCAP file");
    let mut out = SpecRead::default();
    let rest = records(&bytes[8..], &mut out);
    out.trailing = rest;
    out
}

/// Parse records; returns how many bytes at the end were incomplete.
fn records(mut b: &[u8], out: &mut SpecRead) -> usize {
    loop {
        if b.len() < 9 {
            // The closing magic of a clean file, or a cut record header.
            return if b == MAGIC { 0 } else { b.len() };
        }
        let op = b[0];
        let Some(len) = u64le(b, 1) else {
            return b.len();
        };
        let Some(end) = usize::try_from(len).ok().and_then(|l| l.checked_add(9)) else {
            return b.len();
        };
        let Some(content) = b.get(9..end) else {
            return b.len();
        };
        record(op, content, out);
        b = &b[end..];
    }
}

fn record(op: u8, c: &[u8], out: &mut SpecRead) {
    match op {
        0x02 => out.footer = true,
        0x04 => {
            let (Some(id), Some((topic, _))) = (u16le(c, 0), string(c, 4)) else {
                return;
            };
            out.topics.insert(id, topic);
        }
        0x05 => {
            let (Some(ch), Some(seq), Some(log)) = (u16le(c, 0), u32le(c, 2), u64le(c, 6)) else {
                return;
            };
            let topic = out
                .topics
                .get(&ch)
                .cloned()
                .unwrap_or_else(|| format!("?{ch}"));
            out.messages
                .entry(topic)
                .or_default()
                .push((seq, log, c[22..].to_vec()));
        }
        0x06 => {
            // start u64, end u64, uncompressed size u64, crc u32,
            // compression string, records u64 length + bytes.
            let Some((compression, at)) = string(c, 28) else {
                return;
            };
            let Some(n) = u64le(c, at) else { return };
            let Some(data) = c.get(at + 8..at + 8 + n as usize) else {
                return;
            };
            let plain = match compression.as_str() {
                "" => data.to_vec(),
                "zstd" => zstd::decode_all(data).expect("zstd chunk"),
                other => panic!("unexpected chunk compression {other}"),
            };
            out.chunks += 1;
            let left = records(&plain, out);
            assert_eq!(left, 0, "a chunk ends mid-record");
        }
        _ => {}
    }
}

/// Read every `.mcap` file of a directory, in name order.
pub fn read_dir(dir: &std::path::Path) -> Vec<(std::path::PathBuf, SpecRead)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("run directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let r = read(&std::fs::read(&p).expect("read mcap"));
            (p, r)
        })
        .collect()
}
