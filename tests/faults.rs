//! Faults a user injects on purpose, on the default graph: kill or hang
//! (SIGSTOP 300 ms) each process, freeze the whole graph with the cgroup
//! freezer, kill the launcher. Each test on its own prefix, serialized with
//! the graph tests, an observer on the leg commands, the servo feedback and
//! the launcher's events, and checked from the run's summary: the fault is
//! seen (events in order: injected, exited, restarted), the supervisor
//! leaves running for hold, park, fault or stop and comes back to running,
//! the ride goes on (running leg commands after the recovery), zero limit
//! violations, the restart (none for a hang or a freeze), the end parked
//! without a latched fault.
//!
//! Nothing here depends on how fast the host is: no wall-clock maximum for
//! the detection or the recovery (those are measured, docs/faults.md). The
//! run ends when the observer has seen the ride recover (SIGINT), with a
//! long `--duration` only as a fallback and a generous hang guard.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hexacue_common::config::Config;
use hexacue_common::wire::{
    EventKind, GraphEvent, LegCommand, ServoFeedback, SupervisorState, Topic,
};
use hexacue_runtime::cleanup::graph_files;
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{Frame, FrameSubscriber, MONITOR_BUFFER};
use serde_json::Value;

use crate::graph::{
    alive, assert_legs_within_limits, prefix, run_to_summary, serial, started_pids, summary_path,
    GraphRun,
};

/// When the fault is injected, s after every process is ready (the
/// supervisor is normally running by then; the checks do not rely on it).
const FAULT_AT_S: f64 = 5.0;
/// The run's length if the observer never stops it (a fallback: the
/// observer sends SIGINT once the ride has recovered), s.
const RUN_S: &str = "90";
/// Hang guard of one faulted run (not a timing verdict).
const HANG_GUARD: Duration = Duration::from_secs(300);
/// Running leg commands the observer wants to see before a fault it causes
/// itself (the freeze), and after the recovery before it stops the run.
const RUNNING_FRAMES: usize = 50;

/// What a faulted run left behind.
struct Outcome {
    summary: Value,
    stderr: String,
    legs: Vec<Frame<LegCommand>>,
    feedback: Vec<Frame<ServoFeedback>>,
    /// Leg commands the observer had seen when the fault happened: when it
    /// saw the launcher's `injected` event, or when it froze the graph.
    fault_at_leg: usize,
}

fn is_running(f: &Frame<LegCommand>) -> bool {
    f.value.supervisor_state == SupervisorState::Running.code()
}

/// The states the supervisor may go to when it detects a fault.
const DETECTED: [SupervisorState; 4] = [
    SupervisorState::Hold,
    SupervisorState::Parking,
    SupervisorState::Fault,
    SupervisorState::Stopped,
];

fn detected(f: &Frame<LegCommand>) -> bool {
    DETECTED
        .iter()
        .any(|s| s.code() == f.value.supervisor_state)
}

/// Where the ride recovered from the fault in the observed leg commands:
/// from the last running command before `at` (the fault may show in
/// commands the observer drained before it learnt of the fault; from `at`
/// if the ride was not running yet), the first command in one of the
/// [`DETECTED`] states, then the first running one after it. `None` while
/// the sequence is not complete.
fn recovery(legs: &[Frame<LegCommand>], at: usize) -> Option<(usize, usize)> {
    let at = at.min(legs.len());
    let from = legs[..at].iter().rposition(is_running).unwrap_or(at);
    // A restarted supervisor host (kinematics) publishes its first commands
    // (stopped, parked) from a new publisher, and the observer's subscriber
    // may connect to it only after them: then the first command it sees of
    // the new supervisor is `engaging`. Running is followed by engaging only
    // through a restart or a park, so it too shows the ride left running.
    let left = from
        + legs[from..].iter().position(|f| {
            detected(f) || f.value.supervisor_state == SupervisorState::Engaging.code()
        })?;
    let back = left + legs[left..].iter().position(is_running)?;
    Some((left, back))
}

/// Run the default graph with `extra` arguments while observing. `during`
/// is called once, with the launcher's pid, after the observer has seen
/// [`RUNNING_FRAMES`] running leg commands, and returns true when it caused
/// the fault itself; otherwise the fault is the launcher's `--inject`,
/// seen as its `injected` event. Once the observer has seen the ride
/// leave running after the fault and [`RUNNING_FRAMES`] running commands
/// after its return, the launcher gets SIGINT (park, stop).
fn run_faulted(tag: &str, extra: &[&str], during: impl FnOnce(u32) -> bool) -> Outcome {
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
    // History 1, as the launcher opens it.
    let mut events_sub = FrameSubscriber::<GraphEvent>::create_named(
        &g,
        GraphEvent::SERVICE,
        1,
        MONITOR_BUFFER,
        None,
    )
    .expect("event subscriber");
    let mut launcher = GraphRun::run(&p)
        .args(["--duration", RUN_S])
        .args(extra)
        .arg("--summary-json")
        .arg(&json)
        .spawn();
    let (mut legs, mut feedback) = (Vec::new(), Vec::new());
    let end = Instant::now() + HANG_GUARD;
    let mut during = Some(during);
    let mut fault_at_leg: Option<usize> = None;
    let mut interrupted = false;
    while launcher.child().try_wait().expect("try_wait").is_none() {
        assert!(
            Instant::now() < end,
            "hexacue run did not finish within {HANG_GUARD:?} (hang guard)"
        );
        legs_sub.drain(|f| legs.push(f)).expect("legs");
        fb_sub.drain(|f| feedback.push(f)).expect("feedback");
        let mut injected = false;
        events_sub
            .drain(|e| injected |= e.value.kind == EventKind::Inject.code())
            .expect("events");
        if injected && fault_at_leg.is_none() {
            fault_at_leg = Some(legs.len());
        }
        if legs.iter().filter(|f| is_running(f)).count() >= RUNNING_FRAMES {
            if let Some(d) = during.take() {
                if d(launcher.child().id()) {
                    fault_at_leg = Some(legs.len());
                }
            }
        }
        if let (Some(at), false) = (fault_at_leg, interrupted) {
            if recovery(&legs, at).is_some_and(|(_, back)| {
                legs[back..].iter().filter(|f| is_running(f)).count() >= RUNNING_FRAMES
            }) {
                nix::sys::signal::kill(
                    nix::unistd::Pid::from_raw(launcher.child().id() as i32),
                    nix::sys::signal::Signal::SIGINT,
                )
                .expect("SIGINT the launcher");
                interrupted = true;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let status = launcher.wait(Duration::from_secs(1));
    let stderr = launcher.stderr();
    assert!(status.success(), "hexacue run failed: {status}\n{stderr}");
    // Whatever was still buffered.
    legs_sub.drain(|f| legs.push(f)).expect("legs");
    fb_sub.drain(|f| feedback.push(f)).expect("feedback");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("summary json"))
            .expect("valid json");
    let _ = std::fs::remove_file(&json);
    drop((legs_sub, fb_sub, events_sub, g));
    let _ = hexacue_runtime::cleanup::remove_unused_domain(&p);
    assert!(graph_files(&p).is_empty(), "left: {:?}", graph_files(&p));
    let fault_at_leg =
        fault_at_leg.unwrap_or_else(|| panic!("the observer never saw the fault happen\n{stderr}"));
    Outcome {
        summary,
        stderr,
        legs,
        feedback,
        fault_at_leg,
    }
}

fn detected_name(name: &str) -> bool {
    DETECTED.iter().any(|s| s.name() == name)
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

    /// Index in [`Self::events`] of the first event of `source` at or after
    /// index `from` whose text starts with `what`.
    fn event_index(&self, from: usize, source: &str, what: &str) -> usize {
        self.events()
            .iter()
            .enumerate()
            .skip(from)
            .find(|(_, (_, s, w))| s == source && w.starts_with(what))
            .map(|(i, _)| i)
            .unwrap_or_else(|| {
                panic!(
                    "no `{source}: {what}…` event after event {from}: {:?}\n{}",
                    self.events(),
                    self.stderr
                )
            })
    }

    fn restarts(&self, name: &str) -> u64 {
        self.summary["restarts"][name].as_u64().expect("restarts")
    }

    /// The checks of every faulted run, none of them on how long anything
    /// took: within limits all along (commands and the emulated legs); in
    /// the observed leg commands the supervisor goes to hold, park, fault
    /// or stop after the fault and comes back to running, and the ride goes
    /// on running; the summary's transitions show the same (after the last
    /// return to running before `fault_t_s`, the launcher's time of the
    /// fault, when given); the run ends parked without a latched fault.
    fn check(&self, fault_t_s: Option<f64>) {
        let cfg = Config::default();
        assert_legs_within_limits(&self.legs, &cfg);
        let mut check = hexacue_tools::soak::LimitCheck::new(&cfg).expect("limits");
        for f in &self.feedback {
            check.feedback(&f.value);
        }
        assert_eq!(check.violations.total(), 0, "{:?}", check.violations);
        // The commands the drives got: out of running after the fault,
        // then running again, and the ride goes on.
        let state = |f: &Frame<LegCommand>| {
            SupervisorState::from_code(f.value.supervisor_state).map_or("?", |s| s.name())
        };
        let (left, back) = recovery(&self.legs, self.fault_at_leg).unwrap_or_else(|| {
            let seen: Vec<&str> = self.legs[self.fault_at_leg.saturating_sub(1)..]
                .iter()
                .map(state)
                .collect();
            panic!(
                "the leg commands did not leave running and come back after the fault \
                 (states from the fault on: {seen:?})\n{}",
                self.stderr
            )
        });
        let running_after = self.legs[back..].iter().filter(|f| is_running(f)).count();
        assert!(
            running_after >= RUNNING_FRAMES,
            "the ride did not go on: {running_after} running commands after the recovery\n{}",
            self.stderr
        );
        // The launcher's view: the same excursion in the transitions.
        let tr = self.transitions();
        let start = fault_t_s.map_or(0, |t| {
            tr.iter()
                .rposition(|x| x.2 == "running" && x.0 <= t)
                .map_or_else(
                    || tr.iter().position(|x| x.0 >= t).unwrap_or(tr.len()),
                    |i| i + 1,
                )
        });
        let out = tr[start.min(tr.len())..]
            .iter()
            .position(|x| detected_name(&x.2))
            .map(|i| start + i)
            .unwrap_or_else(|| {
                panic!(
                    "no transition to one of {DETECTED:?} after the fault: {tr:?}\n{}",
                    self.stderr
                )
            });
        assert!(
            tr[out + 1..].iter().any(|x| x.2 == "running"),
            "never back to running after {:?}: {tr:?}\n{}",
            tr[out],
            self.stderr
        );
        assert_eq!(
            self.summary["supervisor"]["final_state"], "parked",
            "{:#}",
            self.summary
        );
        assert_eq!(
            self.summary["supervisor"]["fault"], "none",
            "a fault left latched: {:#}",
            self.summary
        );
        println!(
            "after the fault: {} commands until {}, {} until running again; transitions {tr:?}",
            left - self.fault_at_leg.min(left),
            state(&self.legs[left]),
            back - left
        );
    }
}

fn inject(kind: &str, process: &str) -> String {
    format!("{kind}:{process}@{FAULT_AT_S}s")
}

/// Kill `process` (SIGKILL): its exit is seen after the injection and it
/// is restarted after that, once; the supervisor leaves running and the
/// ride comes back.
fn killed(process: &str, tag: &str) {
    let _serial = serial();
    let spec = inject("kill", process);
    let o = run_faulted(tag, &["--inject", &spec], |_| false);
    let inj = o.event_index(0, process, "injected");
    let exited = o.event_index(inj + 1, process, "exited");
    let restarted = o.event_index(exited + 1, process, "restarted");
    assert!(inj < exited && exited < restarted);
    assert_eq!(o.restarts(process), 1, "{}", o.stderr);
    o.check(Some(o.events()[inj].0));
    for pid in started_pids(&o.stderr) {
        assert!(!alive(pid), "process {pid} outlived the run");
    }
}

/// Stop `process` for 300 ms (SIGSTOP, SIGCONT): detected downstream,
/// survived without a restart, back to running.
fn hung(process: &str, tag: &str) {
    let _serial = serial();
    let spec = format!("stop:{process}@{FAULT_AT_S}s+300ms");
    let o = run_faulted(tag, &["--inject", &spec], |_| false);
    let inj = o.event_index(0, process, "injected");
    o.event_index(inj + 1, process, "continued");
    assert_eq!(o.restarts(process), 0, "a hang is no crash\n{}", o.stderr);
    let p = o.summary["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .find(|p| p["name"] == process)
        .expect("process")
        .clone();
    assert_eq!(p["exits"], serde_json::json!(["exit 0"]), "{p:#}");
    o.check(Some(o.events()[inj].0));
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

    /// True once every process of the group is frozen (freezing is not
    /// immediate: the kernel reports when it is done).
    fn is_frozen(&self) -> bool {
        if self.v2 {
            std::fs::read_to_string(self.dir.join("cgroup.events"))
                .is_ok_and(|e| e.lines().any(|l| l.trim() == "frozen 1"))
        } else {
            std::fs::read_to_string(self.dir.join("freezer.state"))
                .is_ok_and(|s| s.trim() == "FROZEN")
        }
    }
}

impl Drop for Freezer {
    fn drop(&mut self) {
        self.freeze(false);
        // Empty once the processes are gone.
        for _ in 0..600 {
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

/// Freeze the launcher and every process of the graph for `ms` (counted
/// from when the kernel reports the group frozen), once the ride runs.
fn frozen(ms: u64, tag: &str) {
    let _serial = serial();
    let Some(freezer) = Freezer::new(tag) else {
        eprintln!("skipped: no cgroup freezer on this machine (v2 cgroup.freeze or v1 freezer)");
        return;
    };
    let mut froze = false;
    let o = run_faulted(tag, &[], |launcher| {
        for pid in family(launcher) {
            freezer.add(pid);
        }
        freezer.freeze(true);
        let end = Instant::now() + Duration::from_secs(60);
        while !freezer.is_frozen() {
            assert!(
                Instant::now() < end,
                "the cgroup did not report frozen within 60 s (hang guard)"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        std::thread::sleep(Duration::from_millis(ms));
        freezer.freeze(false);
        froze = true;
        true
    });
    assert!(froze);
    for p in ["input", "dynamics", "washout", "kinematics", "servo"] {
        assert_eq!(
            o.restarts(p),
            0,
            "{p} restarted after a freeze\n{}",
            o.stderr
        );
    }
    // The stall is counted and reported: every wait that ended during the
    // freeze ended at least `ms` late, beyond the 50 ms stall threshold.
    let stalls: u64 = o.summary["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .map(|p| p["stalls"].as_u64().unwrap_or(0))
        .sum();
    assert!(stalls >= 1, "no stall reported\n{}", o.stderr);
    assert!(
        o.events().iter().any(|(_, _, w)| w.starts_with("stalled")),
        "no stall event\n{}",
        o.stderr
    );
    // Back to running by itself; within limits all along. The freeze is
    // located by the observer (it did it), not by the launcher's clock.
    o.check(None);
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
    let mut launcher = GraphRun::run(&p).spawn();
    let pid = launcher.child().id();
    // Every process of the graph up (the launcher engages once all are
    // ready) and the supervisor running, seen through `hexacue ctl status`.
    crate::graph::wait_ctl(&p, &mut launcher, "running", |t| {
        t.contains("supervisor: running")
    });
    let kids = family(pid);
    assert_eq!(
        kids.len(),
        8,
        "the launcher and its seven children: {kids:?}"
    );
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(pid as i32),
        nix::sys::signal::Signal::SIGKILL,
    )
    .expect("kill -9 the launcher");
    launcher.wait(Duration::from_secs(60));
    let end = Instant::now() + Duration::from_secs(60);
    while kids[1..].iter().any(|&k| alive(k as i32)) {
        assert!(
            Instant::now() < end,
            "children outlived the launcher by 60 s: {kids:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // The next start on the same prefix cleans up and runs.
    let summary = run_to_summary(
        &["run", "--prefix", &p, "--duration", "3", "--quiet"],
        &p,
        Duration::from_secs(180),
    );
    assert_eq!(
        summary["supervisor"]["final_state"], "parked",
        "{summary:#}"
    );
    assert_eq!(summary["supervisor"]["fault"], "none", "{summary:#}");
    assert!(graph_files(&p).is_empty(), "{:?}", graph_files(&p));
}
