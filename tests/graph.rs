//! The process graph over iceoryx2, end to end: the real binary (`hexacue
//! run`, `hexacue node <stage>`), the default launch file, each test on its
//! own graph prefix, each with a watchdog that kills what it started.
//! Timing is asserted only with wide margins (a noisy 2-core VM); the
//! figures belong to the timing benchmark (docs/graph.md, "Figures").
//!
//! The tests run one after the other (a lock): two graphs pinned to the same
//! CPU would measure each other.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use hexacue::chain::Chain;
use hexacue_common::config::Config;
use hexacue_common::wire::{
    status_service, DriverInput, LegCommand, PlatformCommand, ProcessStatus, SupervisorState, Topic,
};
use hexacue_common::Pose;
use hexacue_input::Scenario;
use hexacue_kinematics::StewartPlatform;
use hexacue_runtime::cleanup::{cleanup_dead_nodes, graph_files, remove_unused_domain};
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{Frame, FramePublisher, FrameSubscriber, MONITOR_BUFFER};
use hexacue_runtime::time::monotonic_ns;

pub(crate) static SERIAL: Mutex<()> = Mutex::new(());

pub(crate) fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

pub(crate) fn prefix(tag: &str) -> String {
    format!("g{}{}", std::process::id(), tag)
}

/// The binary, run from a scratch directory: a run the test does not point
/// elsewhere records into `runs/` of its working directory, and that must not
/// be the source tree.
pub(crate) fn hexacue() -> Command {
    let cwd = std::env::temp_dir().join("hexacue-tests-cwd");
    std::fs::create_dir_all(&cwd).expect("scratch working directory");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hexacue"));
    cmd.current_dir(cwd);
    cmd
}

/// Kills the child (and so, by the parent-death signal, its children) when
/// the test ends early.
pub(crate) struct Watchdog(pub(crate) Option<Child>);

impl Watchdog {
    pub(crate) fn child(&mut self) -> &mut Child {
        self.0.as_mut().expect("child")
    }

    /// Wait for exit up to `limit`; kill and fail past it.
    pub(crate) fn wait(&mut self, limit: Duration) -> std::process::ExitStatus {
        let end = Instant::now() + limit;
        loop {
            if let Some(st) = self.child().try_wait().expect("try_wait") {
                return st;
            }
            if Instant::now() > end {
                let _ = self.child().kill();
                let _ = self.child().wait();
                panic!("child did not exit within {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    pub(crate) fn stderr(&mut self) -> String {
        let mut s = String::new();
        if let Some(mut e) = self.child().stderr.take() {
            let _ = e.read_to_string(&mut s);
        }
        s
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            if c.try_wait().ok().flatten().is_none() {
                let _ = c.kill();
                let _ = c.wait();
            }
        }
    }
}

/// Pids the launcher reported as started ("… ready (pid N)", "… restarted
/// `x` (restart 1, pid N)").
pub(crate) fn started_pids(stderr: &str) -> Vec<i32> {
    stderr
        .lines()
        .filter_map(|l| l.split("pid ").nth(1))
        .filter_map(|r| r.trim_end_matches(')').parse().ok())
        .collect()
}

pub(crate) fn alive(pid: i32) -> bool {
    // A zombie would still have /proc/<pid>; a reaped child has none.
    std::path::Path::new(&format!("/proc/{pid}")).exists()
}

pub(crate) fn summary_path(p: &str) -> PathBuf {
    std::env::temp_dir().join(format!("hexacue-{p}-summary.json"))
}

#[test]
fn the_default_graph_runs_end_to_end_within_limits() {
    let _serial = serial();
    let p = prefix("run");
    let json = summary_path(&p);
    let runs = hexacue_test_support::TempDir::new("rec");
    let run_dir = runs.path().join("run");
    let cfg = Config::default();
    // The observer joins first, so it sees every frame from the first one.
    let g = Graph::join(&p, "observer").expect("observer node");
    let mut legs = FrameSubscriber::<LegCommand>::create_named(
        &g,
        LegCommand::SERVICE,
        0,
        MONITOR_BUFFER,
        None,
    )
    .expect("leg subscriber");
    let mut poses = FrameSubscriber::<PlatformCommand>::create_named(
        &g,
        PlatformCommand::SERVICE,
        0,
        MONITOR_BUFFER,
        None,
    )
    .expect("pose subscriber");
    let mut launcher = Watchdog(Some(
        hexacue()
            .args([
                "run",
                "--prefix",
                &p,
                "--duration",
                "8",
                "--quiet",
                "--record",
            ])
            .arg(&run_dir)
            .arg("--summary-json")
            .arg(&json)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("hexacue run"),
    ));
    let mut leg_frames: Vec<Frame<LegCommand>> = Vec::new();
    let mut pose_frames: Vec<Frame<PlatformCommand>> = Vec::new();
    let end = Instant::now() + Duration::from_secs(90);
    let mut names: Vec<String> = Vec::new();
    while launcher.child().try_wait().expect("try_wait").is_none() {
        assert!(Instant::now() < end, "hexacue run did not finish in 90 s");
        legs.drain(|f| leg_frames.push(f)).expect("legs");
        poses.drain(|f| pose_frames.push(f)).expect("poses");
        // Until all seven have named themselves (the last one spawned
        // may still be starting).
        let complete = names.len() == 7 && names.iter().all(|n| n.starts_with("hexacue-"));
        if !complete && !leg_frames.is_empty() {
            names = child_comms(launcher.child().id());
            names.sort();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    // The seven processes ran under their names (one binary, PR_SET_NAME;
    // the kernel keeps 15 bytes).
    assert_eq!(
        names,
        [
            "hexacue-dynamic",
            "hexacue-input",
            "hexacue-kinemat",
            "hexacue-recorde",
            "hexacue-servo",
            "hexacue-visual",
            "hexacue-washout"
        ],
        "process names while running"
    );
    let status = launcher.wait(Duration::from_secs(1));
    let stderr = launcher.stderr();
    assert!(status.success(), "hexacue run failed: {status}\n{stderr}");
    drop((legs, poses, g));

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("summary json"))
            .expect("valid json");
    let _ = std::fs::remove_file(&json);
    // The supervisor reached running (and parked at the end).
    let transitions = summary["supervisor"]["transitions"]
        .as_array()
        .expect("transitions");
    assert!(
        transitions.iter().any(|t| t["to"] == "running"),
        "never running: {transitions:?}\n{stderr}"
    );
    assert_eq!(
        summary["supervisor"]["final_state"], "parked",
        "{summary:#}"
    );
    // ≥ 95 % of the input frames reached the servo.
    let input = summary["input_frames"].as_u64().expect("input_frames");
    let servo = summary["servo_frames"].as_u64().expect("servo_frames");
    assert!(input >= 250, "only {input} frames in ~10 s");
    assert!(
        servo as f64 >= 0.95 * input as f64,
        "{servo} of {input} frames reached the servo"
    );
    let lat = &summary["latency_input_to_servo"];
    assert!(lat["samples"].as_u64().expect("samples") >= servo * 9 / 10);
    assert!(lat["p50_ms"].as_f64().expect("p50") > 0.0);

    assert!(
        leg_frames.len() as u64 >= input,
        "observer saw {} leg commands",
        leg_frames.len()
    );
    assert_legs_within_limits(&leg_frames, &cfg);
    let rig = StewartPlatform::new(&cfg.kinematics).expect("rig");

    // The leg commands follow the ride: while running they are the inverse
    // kinematics of the pose command of the same frame, and they move.
    let running: Vec<&Frame<LegCommand>> = leg_frames
        .iter()
        .filter(|f| f.fresh && f.value.supervisor_state == SupervisorState::Running.code())
        .collect();
    assert!(
        running.len() >= 100,
        "only {} running frames",
        running.len()
    );
    let by_seq: std::collections::HashMap<u64, &Frame<PlatformCommand>> =
        pose_frames.iter().map(|f| (f.header.seq, f)).collect();
    let mut matched = 0;
    for f in &running {
        if let Some(pc) = by_seq.get(&f.header.seq) {
            let ik = rig.inverse(&Pose::from(pc.value));
            if (0..6).all(|i| (ik[i] - f.value.leg_length_m[i]).abs() < 1e-3) {
                matched += 1;
            }
        }
    }
    assert!(
        matched * 10 >= running.len() * 9,
        "{matched} of {} running frames follow the pose",
        running.len()
    );
    let l0: Vec<f64> = running.iter().map(|f| f.value.leg_length_m[0]).collect();
    let (min, max) = l0
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(
        max - min > 1e-3,
        "leg 0 barely moved while running: {min}..{max}"
    );

    // The graph wraps the libraries unchanged: as long as no frame was lost
    // on the way, the washout's pose equals the offline chain's bit for bit.
    let scenario = Scenario::parse("builtin:figure6", &cfg).expect("figure6");
    let mut chain = Chain::new(&cfg, scenario).expect("offline chain");
    let mut compared = 0;
    for (k, f) in pose_frames.iter().enumerate() {
        if f.header.seq != k as u64 {
            break; // first gap: the stages' states diverge from here
        }
        let offline = chain.step().washout.pose;
        assert_eq!(Pose::from(f.value), offline, "frame {k}");
        compared += 1;
    }
    assert!(compared >= 1, "no contiguous frames from seq 0");
    // The recording reads back with a reader written from the MCAP spec:
    // one cleanly closed file; per channel as many messages as the
    // observer saw samples (both subscribed before the first frame, both
    // drained after the last), as many input frames as the input reader
    // says it published in its last status (the launcher stops counting a
    // frame or two before the input reader stops), no sequence gap but the
    // frames the input skipped, a status channel per process.
    let files = crate::mcap_spec::read_dir(&run_dir);
    assert_eq!(files.len(), 1, "one file per recorder start: {files:?}");
    let rec = &files[0].1;
    assert!(rec.footer && rec.trailing == 0, "closed cleanly");
    assert!(
        rec.chunks >= 8,
        "a chunk at least every 500 ms: {}",
        rec.chunks
    );
    let count = |t: &str| rec.messages.get(t).map_or(0, Vec::len);
    assert_eq!(count("leg_command"), leg_frames.len(), "leg_command");
    assert_eq!(
        count("platform_command"),
        pose_frames.len(),
        "platform_command"
    );
    let last_input_status: serde_json::Value =
        serde_json::from_slice(&rec.messages["status/input"].last().expect("input status").2)
            .expect("json");
    assert_eq!(last_input_status["state_name"], "stopping");
    assert_eq!(
        Some(count("driver_input") as u64),
        last_input_status["frames_out"].as_u64(),
        "driver_input"
    );
    assert!(count("driver_input") as u64 >= input);
    assert_eq!(count("washout_tuning"), pose_frames.len(), "washout_tuning");
    for t in ["vehicle_motion", "servo_feedback", "input_source"] {
        assert!(count(t) as u64 >= input, "{t}: {}", count(t));
    }
    for n in [
        "recorder",
        "visual",
        "servo",
        "kinematics",
        "washout",
        "dynamics",
        "input",
    ] {
        assert!(count(&format!("status/{n}")) >= 10, "status/{n}");
    }
    let seqs = |t: &str| -> Vec<u64> {
        rec.messages[t]
            .iter()
            .map(|(_, _, d)| {
                serde_json::from_slice::<serde_json::Value>(d).expect("json")["seq"]
                    .as_u64()
                    .expect("seq")
            })
            .collect()
    };
    // A gap in a frame topic's sequence is a frame the input's clock
    // skipped (a wake-up more than a period late: a host stall, counted in
    // its `frames_lost`), never one the recorder missed: the numbers missing
    // on every frame topic add up to exactly the skipped frames (0 in a run
    // without a stall).
    let skipped = last_input_status["frames_lost"]
        .as_u64()
        .expect("input frames_lost");
    for t in [
        "driver_input",
        "vehicle_motion",
        "platform_command",
        "washout_tuning",
    ] {
        let s = seqs(t);
        assert!(s.windows(2).all(|w| w[1] > w[0]), "{t}: out of order");
        let missing: u64 = s.windows(2).map(|w| w[1] - w[0] - 1).sum();
        assert_eq!(
            missing, skipped,
            "{t}: sequence gaps beyond the skipped frames"
        );
    }
    // The recorder's own gap count agrees, and so does the mcap crate.
    let recording = hexacue_recorder::read::Recording::open(&run_dir).expect("recording");
    assert!(recording.truncated.is_empty(), "{:?}", recording.truncated);
    assert!(
        recording
            .gaps()
            .iter()
            .all(|(_, g)| *g == 0 || *g == skipped),
        "{:?} (input skipped {skipped})",
        recording.gaps()
    );
    assert_eq!(recording.messages("leg_command").len(), leg_frames.len());
    let stats = &recording.metadata["hexacue.recorder"];
    assert!(
        stats["driver_input"].contains(&format!("\"gaps\":{skipped}")),
        "{stats:?}"
    );
    assert!(recording.metadata["hexacue.config"]["toml"].contains("[washout]"));
    let recorder = summary["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .find(|p| p["name"] == "recorder")
        .expect("recorder in the summary")
        .clone();
    assert_eq!(
        recorder["exits"],
        serde_json::json!(["exit 0"]),
        "{recorder:#}"
    );

    assert!(cleanup_dead_nodes(&p).expect("census").alive == 0);
    let _ = remove_unused_domain(&p);
}

/// Every leg command within the supervisor's limits (the soak's
/// [`LimitCheck`](hexacue::soak::LimitCheck)).
pub(crate) fn assert_legs_within_limits(leg_frames: &[Frame<LegCommand>], cfg: &Config) {
    let mut check = hexacue::soak::LimitCheck::new(cfg).expect("limits");
    for f in leg_frames {
        check.command(&f.value);
    }
    assert_eq!(check.violations.total(), 0, "{:?}", check.violations);
}

/// `hexacue ctl status` output.
fn ctl_status(p: &str) -> String {
    let out = hexacue()
        .args(["ctl", "status", "--prefix", p])
        .output()
        .expect("ctl");
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// The supervisor's transition count from a ctl answer.
fn transitions(ctl: &str) -> Option<u64> {
    ctl.split("transitions: ")
        .nth(1)?
        .split(',')
        .next()?
        .trim()
        .parse()
        .ok()
}

/// Wait until `ctl status` satisfies `ok`, while the launcher runs.
pub(crate) fn wait_ctl(
    p: &str,
    launcher: &mut Watchdog,
    what: &str,
    ok: impl Fn(&str) -> bool,
) -> String {
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let text = ctl_status(p);
        if ok(&text) {
            return text;
        }
        assert!(
            launcher.child().try_wait().expect("try_wait").is_none(),
            "launcher exited early"
        );
        assert!(Instant::now() < end, "{what} not within 60 s: {text}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// `/proc/PID/comm` of every child of `parent`.
fn child_comms(parent: u32) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let ppid = stat[close + 2..]
            .split(' ')
            .nth(1)
            .and_then(|v| v.parse::<u32>().ok());
        if ppid == Some(parent) {
            out.push(stat[open + 1..close].to_string());
        }
    }
    out
}

/// The pid of the child of `parent` running `comm` (from /proc).
pub(crate) fn child_pid(parent: u32, comm: &str) -> Option<i32> {
    for e in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid ...
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let name = &stat[open + 1..close];
        let ppid = stat[close + 2..]
            .split(' ')
            .nth(1)
            .and_then(|v| v.parse::<u32>().ok());
        if name == comm && ppid == Some(parent) {
            return stat[..open].trim().parse().ok();
        }
    }
    None
}

#[test]
fn a_killed_stage_is_restarted_and_sigint_parks_then_stops_cleanly() {
    let _serial = serial();
    let p = prefix("int");
    let json = summary_path(&p);
    let mut launcher = Watchdog(Some(
        hexacue()
            .args([
                "run",
                "--prefix",
                &p,
                "--quiet",
                "--no-record",
                "--summary-json",
            ])
            .arg(&json)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("hexacue run"),
    ));
    // Running, seen through `hexacue ctl status`.
    let text = wait_ctl(&p, &mut launcher, "running", |t| {
        t.contains("supervisor: running")
    });
    assert!(text.contains("servo") && text.contains("washout"), "{text}");
    let before = transitions(&text).expect("transition count");
    // kill -9 the washout: the supervisor holds, parks; the launcher cleans
    // up the dead node and restarts the washout; the supervisor re-engages.
    let washout = child_pid(launcher.child().id(), "hexacue-washout").expect("washout pid");
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(washout),
        nix::sys::signal::Signal::SIGKILL,
    )
    .expect("kill -9");
    wait_ctl(&p, &mut launcher, "re-engaged", |t| {
        t.contains("supervisor: running") && transitions(t).is_some_and(|n| n >= before + 4)
    });
    // SIGINT: park, then stop in order, exit 0.
    let pid = nix::unistd::Pid::from_raw(launcher.child().id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).expect("SIGINT");
    let status = launcher.wait(Duration::from_secs(60));
    let mut out = String::new();
    if let Some(mut o) = launcher.child().stdout.take() {
        let _ = o.read_to_string(&mut out);
    }
    let stderr = launcher.stderr();
    assert!(status.success(), "exit {status}\n{stderr}");
    assert!(stderr.contains("signal: parking"), "{stderr}");
    assert!(stderr.contains("washout: restarted"), "{stderr}");
    assert!(out.contains("supervisor: final parked"), "{out}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("summary json"))
            .expect("valid json");
    let _ = std::fs::remove_file(&json);
    assert_eq!(summary["restarts"]["washout"], 1, "{summary:#}");
    assert_eq!(summary["ended_by"], "signal");
    // A clean stop: no child left, no iceoryx2 file of the prefix left.
    let pids = started_pids(&stderr);
    assert_eq!(
        pids.len(),
        7,
        "six started (the visual link too), one restarted: {stderr}"
    );
    assert!(pids.contains(&washout));
    for pid in pids {
        assert!(!alive(pid), "process {pid} outlived the launcher");
    }
    assert!(
        graph_files(&p).is_empty(),
        "left behind: {:?}",
        graph_files(&p)
    );
}

#[test]
fn a_stage_whose_upstream_goes_silent_reports_misses_within_period_plus_grace() {
    let _serial = serial();
    let p = prefix("dl");
    let cfg = Config::default();
    let deadline_ns = cfg.graph.deadline_ns();
    let g = Graph::join(&p, "upstream").expect("node");
    let mut upstream = FramePublisher::<DriverInput>::create(&g, deadline_ns).expect("publisher");
    let mut status = FrameSubscriber::<ProcessStatus>::create_named(
        &g,
        &status_service("dynamics"),
        1,
        MONITOR_BUFFER,
        None,
    )
    .expect("status subscriber");
    let mut stage = Watchdog(Some(
        hexacue()
            .args(["node", "dynamics", "--prefix", &p, "--log", "warn"])
            .stderr(Stdio::piped())
            .spawn()
            .expect("hexacue node dynamics"),
    ));
    let mut samples: Vec<Frame<ProcessStatus>> = Vec::new();
    let end = Instant::now() + Duration::from_secs(20);
    while !samples.iter().any(|s| s.value.state != 0) {
        assert!(Instant::now() < end, "dynamics not ready");
        status.drain(|f| samples.push(f)).expect("status");
        std::thread::sleep(Duration::from_millis(5));
    }
    // One second of frames on an absolute 20 ms schedule.
    let t0 = monotonic_ns();
    let mut last_sent = 0;
    for k in 0..50u64 {
        hexacue_runtime::time::sleep_until_ns(t0 + k * 20_000_000).expect("sleep");
        last_sent = upstream
            .publish_origin(k, DriverInput::default())
            .expect("send");
        status.drain(|f| samples.push(f)).expect("status");
    }
    std::thread::sleep(Duration::from_millis(15));
    status.drain(|f| samples.push(f)).expect("status");
    let before = samples.last().map_or(0, |s| s.value.deadline_misses);
    let frames_in = samples.last().map_or(0, |s| s.value.frames_in);
    assert!(frames_in >= 45, "stage received {frames_in} of 50 frames");
    assert!(
        before <= 3,
        "{before} misses while frames arrived every 20 ms"
    );
    // Silence for 600 ms.
    let silent_from = samples.len();
    let quiet_end = last_sent + 600_000_000;
    while monotonic_ns() < quiet_end {
        status.drain(|f| samples.push(f)).expect("status");
        std::thread::sleep(Duration::from_millis(2));
    }
    let first_miss = samples[silent_from..]
        .iter()
        .find(|s| s.value.deadline_misses > before)
        .expect("a miss was reported");
    let after_ns = first_miss.header.publish_time_ns - last_sent;
    // Never before period + grace; reported within it plus a wide margin
    // for the kernel tick (4 ms) and VM scheduling.
    assert!(
        after_ns >= deadline_ns,
        "miss reported {after_ns} ns after the last frame"
    );
    assert!(
        after_ns <= deadline_ns + 75_000_000,
        "miss reported only {after_ns} ns after the last frame"
    );
    // ...and then one per period: ≈ (600 − 25)/20 + 1 ≈ 29.
    let misses = samples.last().map_or(0, |s| s.value.deadline_misses) - before;
    assert!(
        (15..=40).contains(&misses),
        "{misses} misses in 600 ms of silence"
    );
    let _ = nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(stage.child().id() as i32),
        nix::sys::signal::Signal::SIGTERM,
    );
    let st = stage.wait(Duration::from_secs(10));
    assert!(st.success(), "dynamics exit {st}: {}", stage.stderr());
    drop((upstream, status, g));
    assert!(remove_unused_domain(&p).expect("cleanup"));
    assert!(graph_files(&p).is_empty(), "{:?}", graph_files(&p));
}

#[test]
fn a_launch_file_with_a_cycle_is_refused_with_exit_2() {
    let dir = std::env::temp_dir().join(format!("hexacue-graph-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("cycle.toml");
    std::fs::write(
        &file,
        "[graph]\nprefix = \"cyc\"\n\
         [[process]]\nname = \"a\"\nstage = \"input\"\nstart_after = [\"b\"]\n\
         [[process]]\nname = \"b\"\nstage = \"servo\"\nstart_after = [\"a\"]\n",
    )
    .expect("write");
    let out = hexacue().arg("run").arg(&file).output().expect("run");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cycle") && err.contains("a → b → a"), "{err}");
}

/// Issue 8's harsh ride through the graph (full-lock steering at speed, up
/// to 250 N·m, 30 s): the washout keeps it inside the workspace, so the
/// supervisor rejects nothing and the ride ends parked by its end.
#[test]
fn a_harsh_random_ride_through_the_graph_ends_parked_by_the_ride_end() {
    let _serial = serial();
    let p = prefix("harsh");
    let json = summary_path(&p);
    let out = hexacue()
        .args([
            "run",
            "--prefix",
            &p,
            "--quiet",
            "--scenario",
            "builtin:random:5",
            "--at-end",
            "stop",
            "--set",
            "sim.random.steer_amplitude_rad=0.785",
            "--set",
            "sim.random.pedal_torque_max_nm=250.0",
            "--set",
            "sim.random.duration_s=30.0",
            "--summary-json",
        ])
        .arg(&json)
        .output()
        .expect("hexacue run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("summary")).expect("json");
    let _ = std::fs::remove_file(&json);
    assert_eq!(summary["ended_by"], "ride-end", "{summary:#}");
    assert_eq!(
        summary["supervisor"]["final_state"], "parked",
        "{summary:#}"
    );
    assert_eq!(summary["supervisor"]["rejected"], 0, "{summary:#}");
    let tr = summary["supervisor"]["transitions"]
        .as_array()
        .expect("transitions");
    assert!(
        tr.iter().all(|t| t["to"] != "hold" && t["to"] != "fault"),
        "{tr:?}"
    );
    assert!(summary["duration_s"].as_f64().expect("duration") >= 29.0);
}
