//! Faults a user injects on purpose, on the default graph: kill or hang
//! (SIGSTOP 300 ms) each process, freeze the whole graph with the cgroup
//! freezer, kill the launcher. Each test on its own prefix, serialized with
//! the graph tests, an observer on the leg commands and the servo feedback,
//! and checked from the run's summary: detection, the supervisor's
//! transitions, zero limit violations, the restart (none for a hang or a
//! freeze), the return to running, the end parked.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use hexacue_common::config::Config;
use hexacue_common::wire::{LegCommand, ServoFeedback, Topic};
use hexacue_runtime::cleanup::graph_files;
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{Frame, FrameSubscriber, MONITOR_BUFFER};
use serde_json::Value;

use crate::graph::{
    alive, assert_legs_within_limits, hexacue, prefix, serial, started_pids, summary_path, Watchdog,
};

/// When the fault is injected, s after every process is ready (the
/// supervisor is running by then).
const FAULT_AT_S: f64 = 5.0;
/// The run's length, s.
const RUN_S: &str = "15";

/// What a faulted run left behind.
struct Outcome {
    summary: Value,
    stderr: String,
    legs: Vec<Frame<LegCommand>>,
    feedback: Vec<Frame<ServoFeedback>>,
}

/// Run the default graph with `extra` arguments while observing, and
/// optionally do `during(launcher pid)` once the ride runs.
fn run_faulted(tag: &str, extra: &[&str], during: impl FnOnce(u32)) -> Outcome {
    let p = prefix(tag);
    let json = summary_path(&p);
    let g = Graph::join(&p, "observer").expect("observer node");
    let mut legs_sub = FrameSubscriber::<LegCommand>::create_named(
        &g,
        LegCommand::SERVICE,
        0,
        MONITOR_BUFFER,
        None,
    )
    .expect("leg subscriber");
    let mut fb_sub = FrameSubscriber::<ServoFeedback>::create_named(
        &g,
        ServoFeedback::SERVICE,
        0,
        MONITOR_BUFFER,
        None,
    )
    .expect("feedback subscriber");
    let mut launcher = Watchdog(Some(
        hexacue()
            .args(["run", "--prefix", &p, "--duration", RUN_S, "--quiet"])
            .args(extra)
            .arg("--summary-json")
            .arg(&json)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("hexacue run"),
    ));
    let (mut legs, mut feedback) = (Vec::new(), Vec::new());
    let end = Instant::now() + Duration::from_secs(120);
    let mut during = Some(during);
    let t0 = Instant::now();
    while launcher.child().try_wait().expect("try_wait").is_none() {
        assert!(Instant::now() < end, "hexacue run did not finish");
        legs_sub.drain(|f| legs.push(f)).expect("legs");
        fb_sub.drain(|f| feedback.push(f)).expect("feedback");
        if t0.elapsed() > Duration::from_secs(4) {
            if let Some(d) = during.take() {
                d(launcher.child().id());
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let status = launcher.wait(Duration::from_secs(1));
    let stderr = launcher.stderr();
    assert!(status.success(), "hexacue run failed: {status}\n{stderr}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("summary json"))
            .expect("valid json");
    let _ = std::fs::remove_file(&json);
    drop((legs_sub, fb_sub, g));
    let _ = hexacue_runtime::cleanup::remove_unused_domain(&p);
    assert!(graph_files(&p).is_empty(), "left: {:?}", graph_files(&p));
    Outcome {
        summary,
        stderr,
        legs,
        feedback,
    }
}

impl Outcome {
    /// The supervisor's transitions as (t, from, to).
    fn transitions(&self) -> Vec<(f64, String, String)> {
        self.summary["supervisor"]["transitions"]
            .as_array()
            .expect("transitions")
            .iter()
            .map(|t| {
                (
                    t["t_s"].as_f64().expect("t"),
                    t["from"].as_str().expect("from").to_string(),
                    t["to"].as_str().expect("to").to_string(),
                )
            })
            .collect()
    }

    /// Seconds from the launcher's start to the injection (the event).
    fn injected_at(&self) -> f64 {
        self.events()
            .iter()
            .find(|(_, _, w)| w.starts_with("injected"))
            .map(|e| e.0)
            .unwrap_or_else(|| panic!("no injection event\n{}", self.stderr))
    }

    fn events(&self) -> Vec<(f64, String, String)> {
        self.summary["events"]
            .as_array()
            .expect("events")
            .iter()
            .map(|e| {
                (
                    e["t_s"].as_f64().expect("t"),
                    e["source"].as_str().expect("source").to_string(),
                    e["what"].as_str().expect("what").to_string(),
                )
            })
            .collect()
    }

    fn restarts(&self, name: &str) -> u64 {
        self.summary["restarts"][name].as_u64().expect("restarts")
    }

    /// The common checks: within limits all along (commands and the
    /// emulated legs), left running after `from_s` and running again within
    /// `back_within_s`, ended parked. Returns (first transition after the
    /// fault, the time back to running), s.
    fn check(&self, from_s: f64, back_within_s: f64) -> (f64, f64) {
        let cfg = Config::default();
        assert_legs_within_limits(&self.legs, &cfg);
        let mut check = hexacue::soak::LimitCheck::new(&cfg).expect("limits");
        for f in &self.feedback {
            check.feedback(&f.value);
        }
        assert_eq!(check.violations.total(), 0, "{:?}", check.violations);
        let tr = self.transitions();
        let left = tr
            .iter()
            .find(|t| t.0 >= from_s && t.1 == "running")
            .unwrap_or_else(|| {
                panic!("never left running after {from_s}: {tr:?}\n{}", self.stderr)
            });
        let back = tr
            .iter()
            .find(|t| t.0 > left.0 && t.2 == "running")
            .unwrap_or_else(|| panic!("never back to running: {tr:?}\n{}", self.stderr));
        assert!(
            back.0 - from_s <= back_within_s,
            "back to running {:.2} s after the fault: {tr:?}",
            back.0 - from_s
        );
        assert_eq!(
            self.summary["supervisor"]["final_state"], "parked",
            "{:#}",
            self.summary
        );
        println!(
            "left running {:.3} s and back {:.2} s after the fault; transitions {tr:?}",
            left.0 - from_s,
            back.0 - from_s
        );
        (left.0 - from_s, back.0 - from_s)
    }
}

fn inject(kind: &str, process: &str) -> String {
    format!("{kind}:{process}@{FAULT_AT_S}s")
}

/// Kill `process` (SIGKILL): detected, restarted once, back to running.
fn killed(process: &str, tag: &str) {
    let _serial = serial();
    let spec = inject("kill", process);
    let o = run_faulted(tag, &["--inject", &spec], |_| {});
    let at = o.injected_at();
    let exited = o
        .events()
        .into_iter()
        .find(|(t, s, w)| *t >= at && s == process && w.starts_with("exited"))
        .unwrap_or_else(|| panic!("no exit seen\n{}", o.stderr));
    // The launcher sees the death from the child's exit, within its poll.
    assert!(
        exited.0 - at < 0.25,
        "death seen {:.3} s late",
        exited.0 - at
    );
    assert_eq!(o.restarts(process), 1, "{}", o.stderr);
    let (left, _) = o.check(at, 8.0);
    assert!(left < 0.5, "detected {left:.3} s after the kill");
    for pid in started_pids(&o.stderr) {
        assert!(!alive(pid), "process {pid} outlived the run");
    }
}

/// Stop `process` for 300 ms (SIGSTOP, SIGCONT): detected downstream,
/// survived without a restart, back to running.
fn hung(process: &str, tag: &str) {
    let _serial = serial();
    let spec = format!("stop:{process}@{FAULT_AT_S}s+300ms");
    let o = run_faulted(tag, &["--inject", &spec], |_| {});
    let at = o.injected_at();
    assert_eq!(o.restarts(process), 0, "a hang is no crash\n{}", o.stderr);
    let p = o.summary["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .find(|p| p["name"] == process)
        .expect("process")
        .clone();
    assert_eq!(p["exits"], serde_json::json!(["exit 0"]), "{p:#}");
    let (left, _) = o.check(at, 8.0);
    // Period + grace downstream, a wide margin for the VM.
    assert!(left < 0.5, "detected {left:.3} s after the stop");
}

#[test]
fn kill_input() {
    killed("input", "ki");
}
#[test]
fn kill_dynamics() {
    killed("dynamics", "kd");
}
#[test]
fn kill_washout() {
    killed("washout", "kw");
}
#[test]
fn kill_kinematics() {
    killed("kinematics", "kk");
}
#[test]
fn kill_servo() {
    killed("servo", "ks");
}
#[test]
fn hang_input() {
    hung("input", "hi");
}
#[test]
fn hang_dynamics() {
    hung("dynamics", "hd");
}
#[test]
fn hang_washout() {
    hung("washout", "hw");
}
#[test]
fn hang_kinematics() {
    hung("kinematics", "hk");
}
#[test]
fn hang_servo() {
    hung("servo", "hs");
}

/// The cgroup freezer (v2 `cgroup.freeze` or v1 `freezer.state`): a
/// process group frozen without any signal, like `docker pause`.
struct Freezer {
    dir: PathBuf,
    v2: bool,
}

impl Freezer {
    fn new(tag: &str) -> Option<Freezer> {
        let name = format!("hexacue-test-{}-{tag}", std::process::id());
        for (root, v2) in [
            ("/sys/fs/cgroup", true),
            ("/sys/fs/cgroup/unified", true),
            ("/sys/fs/cgroup/freezer", false),
        ] {
            let marker = if v2 {
                "cgroup.controllers"
            } else {
                "freezer.state"
            };
            let probe = if v2 {
                Path::new(root).join(marker)
            } else {
                Path::new(root).join("tasks")
            };
            if !probe.exists() {
                continue;
            }
            let dir = Path::new(root).join(&name);
            if std::fs::create_dir(&dir).is_ok() {
                let ok = if v2 {
                    dir.join("cgroup.freeze").exists()
                } else {
                    dir.join("freezer.state").exists()
                };
                if ok {
                    return Some(Freezer { dir, v2 });
                }
                let _ = std::fs::remove_dir(&dir);
            }
        }
        None
    }

    fn add(&self, pid: u32) {
        std::fs::write(self.dir.join("cgroup.procs"), pid.to_string()).expect("move to cgroup");
    }

    fn freeze(&self, on: bool) {
        if self.v2 {
            std::fs::write(self.dir.join("cgroup.freeze"), if on { "1" } else { "0" })
        } else {
            std::fs::write(
                self.dir.join("freezer.state"),
                if on { "FROZEN" } else { "THAWED" },
            )
        }
        .expect("freeze");
    }
}

impl Drop for Freezer {
    fn drop(&mut self) {
        self.freeze(false);
        // Empty once the processes are gone.
        for _ in 0..100 {
            if std::fs::remove_dir(&self.dir).is_ok() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// Pids of `parent` and its children.
fn family(parent: u32) -> Vec<u32> {
    let mut out = vec![parent];
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        let Some(close) = stat.rfind(')') else {
            continue;
        };
        let ppid = stat[close + 2..]
            .split(' ')
            .nth(1)
            .and_then(|v| v.parse::<u32>().ok());
        if ppid == Some(parent) {
            if let Ok(pid) = stat[..stat.find(' ').unwrap_or(0)].parse() {
                out.push(pid);
            }
        }
    }
    out
}

fn frozen(ms: u64, tag: &str) {
    let _serial = serial();
    let Some(freezer) = Freezer::new(tag) else {
        eprintln!("skipped: no cgroup freezer on this machine (v2 cgroup.freeze or v1 freezer)");
        return;
    };
    let mut frozen_at = None;
    let o = run_faulted(tag, &[], |launcher| {
        for pid in family(launcher) {
            freezer.add(pid);
        }
        freezer.freeze(true);
        frozen_at = Some(Instant::now());
        std::thread::sleep(Duration::from_millis(ms));
        freezer.freeze(false);
    });
    assert!(frozen_at.is_some());
    for p in ["input", "dynamics", "washout", "kinematics", "servo"] {
        assert_eq!(
            o.restarts(p),
            0,
            "{p} restarted after a freeze\n{}",
            o.stderr
        );
    }
    // The stall is counted and reported.
    let stalls: u64 = o.summary["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .map(|p| p["stalls"].as_u64().unwrap_or(0))
        .sum();
    assert!(stalls >= 1, "no stall reported\n{}", o.stderr);
    let at = o
        .events()
        .into_iter()
        .find(|(_, _, w)| w.starts_with("stalled"))
        .map(|e| e.0)
        .unwrap_or_else(|| panic!("no stall event\n{}", o.stderr));
    // Back to running by itself; within limits all along.
    o.check(at - 1.0, 8.0);
}

#[test]
fn a_whole_graph_frozen_for_100_ms_comes_back_by_itself() {
    frozen(100, "f1");
}

#[test]
fn a_whole_graph_frozen_for_500_ms_comes_back_by_itself() {
    frozen(500, "f5");
}

#[test]
fn a_killed_launcher_leaves_no_process_and_the_next_start_is_clean() {
    let _serial = serial();
    let p = prefix("kl");
    let mut launcher = Watchdog(Some(
        hexacue()
            .args(["run", "--prefix", &p, "--quiet"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("hexacue run"),
    ));
    let pid = launcher.child().id();
    let end = Instant::now() + Duration::from_secs(60);
    let mut kids = Vec::new();
    while kids.len() < 6 {
        assert!(Instant::now() < end, "graph did not start");
        kids = family(pid);
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(2));
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(pid as i32),
        nix::sys::signal::Signal::SIGKILL,
    )
    .expect("kill -9 the launcher");
    launcher.wait(Duration::from_secs(5));
    let end = Instant::now() + Duration::from_secs(10);
    while kids[1..].iter().any(|&k| alive(k as i32)) {
        assert!(Instant::now() < end, "children outlived the launcher");
        std::thread::sleep(Duration::from_millis(50));
    }
    // The next start on the same prefix cleans up and runs.
    let json = summary_path(&p);
    let out = hexacue()
        .args([
            "run",
            "--prefix",
            &p,
            "--duration",
            "3",
            "--quiet",
            "--summary-json",
        ])
        .arg(&json)
        .output()
        .expect("second run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("json");
    let _ = std::fs::remove_file(&json);
    assert_eq!(
        summary["supervisor"]["final_state"], "parked",
        "{summary:#}"
    );
    assert!(graph_files(&p).is_empty(), "{:?}", graph_files(&p));
}
