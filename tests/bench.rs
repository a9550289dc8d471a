//! `hexacue bench jitter` end to end, short and with both cores loaded:
//! the whole graph with its real-time settings, the probe and the bare
//! chain in one run. Wide margins only (a noisy 2-core VM); the figures
//! themselves are in docs/realtime.md.

use std::process::Stdio;
use std::time::Duration;

use serde_json::Value;

use crate::graph::{hexacue, prefix, serial, Watchdog};

/// Runs of 4 s one deadline-miss check may take. A host stall of a few tens
/// of milliseconds (this VM has them, with the cores loaded or not) misses
/// a frame on every link at once; the graph's own slowness misses in every
/// run. So a run with too many misses is repeated, and the check fails
/// only when every run missed: a stage too slow for its frame, or not at
/// its real-time priority, fails all of them.
const ATTEMPTS: usize = 3;

/// One run: everything that must hold in every run is asserted here; the
/// deadline-miss count comes back as `Err` (with the run's figures) when it
/// reaches 1 % of the frames.
fn one_run(attempt: usize) -> Result<(), String> {
    let dir = hexacue_test_support::TempDir::new("bench");
    let json = dir.path().join("bench.json");
    let mut w = Watchdog(Some(
        hexacue()
            .args(["bench", "jitter", "--duration", "4", "--stress", "2"])
            .arg("--prefix")
            .arg(prefix(&format!("bench{attempt}")))
            .arg("--json")
            .arg(&json)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn hexacue bench jitter"),
    ));
    let st = w.wait(Duration::from_secs(40));
    let err = w.stderr();
    assert!(st.success(), "bench failed: {st}\n{err}");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
    let g = &r["graph"];
    let published = g["frames_published"].as_u64().expect("frames");
    assert!(published >= 150, "only {published} frames in 4 s: {g}");
    assert_eq!(g["frames_lost"], 0, "frames lost end to end: {g}");
    let p50 = g["e2e"]["p50_us"].as_f64().expect("p50");
    assert!(p50 > 0.0 && p50 < 2000.0, "e2e p50 {p50} µs");
    // Both baselines ran in the same run.
    assert!(r["probe"]["samples"].as_u64().expect("probe") >= 100);
    assert!(r["bare"]["e2e"]["samples"].as_u64().expect("bare") >= 100);
    assert_eq!(
        r["bare"]["frames_lost"], 0,
        "bare chain lost frames: {}",
        r["bare"]
    );
    // Allocation counts: after warm-up every process of the chain allocates
    // exactly what iceoryx2 allocates per loan and per received request,
    // nothing of its own.
    let stages = g["stages"].as_array().expect("stages");
    assert_eq!(stages.len(), 5);
    for s in stages {
        let a = s["allocations_after_warmup"].as_u64();
        let l = s["iceoryx2_loans_after_warmup"].as_u64();
        assert!(a.is_some() && l.is_some(), "no allocation count: {s}");
        assert!(l.unwrap_or(0) > 50, "counted over too few frames: {s}");
        assert_eq!(a, l, "{} allocated beyond iceoryx2's loans: {s}", s["name"]);
    }
    for p in r["run_summary"]["processes"].as_array().expect("processes") {
        assert!(
            p["counting_since_frame"].as_u64().unwrap_or(0) > 0,
            "not warm: {p}"
        );
        assert_eq!(p["own_allocations_after_warmup"], 0, "{p}");
    }
    let links = r["run_summary"]["links"].as_array().expect("links");
    let misses: u64 = links
        .iter()
        .map(|l| l["deadline_misses"].as_u64().expect("misses"))
        .sum();
    if (misses as f64) < 0.01 * published as f64 {
        return Ok(());
    }
    let per_link: Vec<String> = links
        .iter()
        .map(|l| format!("{}←{}: {}", l["consumer"], l["topic"], l["deadline_misses"]))
        .collect();
    let stalls: Vec<String> = r["run_summary"]["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .map(|p| {
            format!(
                "{} {} ({} ms)",
                p["name"], p["stalls"], p["longest_stall_ms"]
            )
        })
        .collect();
    Err(format!(
        "run {attempt}: {misses} deadline misses in {published} frames [{}]; \
         probe {}; stalls seen by the processes [{}]",
        per_link.join(", "),
        r["probe"],
        stalls.join(", ")
    ))
}

#[test]
fn a_short_loaded_run_loses_no_frame_and_allocates_nothing_after_warm_up() {
    let _guard = serial();
    let mut failed = Vec::new();
    for attempt in 1..=ATTEMPTS {
        match one_run(attempt) {
            Ok(()) => {
                for f in &failed {
                    eprintln!("repeated after a run with misses: {f}");
                }
                return;
            }
            Err(e) => failed.push(e),
        }
    }
    panic!(
        "every one of {ATTEMPTS} runs missed deadlines:\n{}",
        failed.join("\n")
    );
}
