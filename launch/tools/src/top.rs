//! `hexacue top`: a live monitor of a running graph in the terminal
//! (ratatui). It reads the status topics and the leg-command, servo-feedback
//! and washout-tuning topics with monitor buffers and no listener, like the
//! launcher, so the graph's timing does not see it. Shown: every process's
//! state, frame rate (from its `frames_out`), deadline misses, lost frames,
//! latency (last and largest since the frame's origin), restarts (seen as a
//! status sequence that starts again); the supervisor's state; the
//! end-to-end latency percentiles input → servo; six leg bars against the
//! length limits; the fuzzy tuner's current inputs and outputs. `q` or
//! Ctrl-C quits; `--once` prints one screen as text (no terminal needed).

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use anyhow::{Context, Result};
use hexacue_common::config::Config;
use hexacue_common::wire::{
    status_service, LegCommand, ProcessState, ProcessStatus, ServoFeedback, StageKind,
    SupervisorState, Topic, WashoutTuning,
};
use hexacue_kinematics::StewartPlatform;
use hexacue_launcher::percentiles::{Ms, Percentiles};
use hexacue_runtime::graph::{validate_prefix, Graph, DEFAULT_PREFIX};
use hexacue_runtime::ports::{FrameSubscriber, MONITOR_BUFFER};
use hexacue_runtime::time::monotonic_ns;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::widgets::{Block, Borders, Gauge, Paragraph, Row, Table};
use ratatui::Frame;

use hexacue_common::UsageError;

/// `hexacue top` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct TopArgs {
    /// Graph prefix.
    #[arg(long, default_value = DEFAULT_PREFIX, value_name = "PREFIX")]
    pub prefix: String,
    /// Redraw every MS milliseconds.
    #[arg(long, default_value_t = 250, value_name = "MS")]
    pub refresh_ms: u64,
    /// Sample for one refresh period, print one screen as text and exit.
    #[arg(long)]
    pub once: bool,
}

/// One process as shown.
#[derive(Debug, Clone, Default)]
pub struct ProcRow {
    /// Newest status.
    pub status: ProcessStatus,
    /// Frames out per second over the last seconds.
    pub fps: f64,
    /// Restarts seen since `top` started.
    pub restarts: u32,
    last_seq: u64,
    history: VecDeque<(u64, u64)>,
}

/// What the screen shows.
#[derive(Debug, Clone, Default)]
pub struct Model {
    /// Graph prefix.
    pub prefix: String,
    /// Processes by name.
    pub processes: BTreeMap<String, ProcRow>,
    /// Newest leg command.
    pub legs: Option<LegCommand>,
    /// Leg limits, m.
    pub leg_limits: (f64, f64),
    /// Newest washout tuning.
    pub tuning: Option<WashoutTuning>,
    /// Recent end-to-end latencies, ns.
    pub latencies_ns: VecDeque<u64>,
}

impl Model {
    /// Take a status sample (`seq` its sample number, `now_ns` when seen).
    pub fn status(&mut self, name: &str, seq: u64, s: ProcessStatus, now_ns: u64) {
        let row = self.processes.entry(name.to_string()).or_default();
        if seq < row.last_seq {
            row.restarts += 1;
            row.history.clear();
        }
        row.last_seq = seq;
        row.status = s;
        row.history.push_back((now_ns, s.frames_out));
        while row
            .history
            .front()
            .is_some_and(|(t, _)| now_ns.saturating_sub(*t) > 3_000_000_000)
        {
            row.history.pop_front();
        }
        if let (Some(a), Some(b)) = (row.history.front(), row.history.back()) {
            if b.0 > a.0 {
                row.fps = b.1.saturating_sub(a.1) as f64 / ((b.0 - a.0) as f64 * 1e-9);
            }
        }
    }

    /// p50, p99, max of the recent latencies, ms.
    pub fn percentiles(&self) -> Option<(f64, f64, f64)> {
        if self.latencies_ns.is_empty() {
            return None;
        }
        let mut v: Vec<u64> = self.latencies_ns.iter().copied().collect();
        let p = Percentiles::<Ms>::of(&mut v);
        Some((p.p50, p.p99, p.max))
    }

    fn supervisor(&self) -> &'static str {
        self.processes
            .values()
            .find(|p| p.status.stage == StageKind::Kinematics.code())
            .and_then(|p| SupervisorState::from_code(p.status.supervisor_state))
            .map_or("?", |s| s.name())
    }
}

/// Draw `m` on `f`.
pub fn render(f: &mut Frame, m: &Model) {
    let area = f.area();
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(3),
            Constraint::Length(m.processes.len() as u16 + 3),
            Constraint::Length(8),
            Constraint::Min(6),
        ])
        .split(area);
    render_heading(f, m, rows[0]);
    render_processes(f, m, rows[1]);
    let cols = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(50), Constraint::Percentage(50)])
        .split(rows[2]);
    render_legs(f, m, cols[0]);
    f.render_widget(
        Paragraph::new(tuning_text(m.tuning.as_ref()))
            .block(Block::default().borders(Borders::ALL).title("fuzzy tuner")),
        cols[1],
    );
}

/// The graph, the supervisor and the latency.
fn render_heading(f: &mut Frame, m: &Model, area: Rect) {
    let lat = m
        .percentiles()
        .map_or("no frames yet".to_string(), |(a, b, c)| {
            format!("latency input → servo p50 {a:.3} ms  p99 {b:.3} ms  max {c:.3} ms")
        });
    f.render_widget(
        Paragraph::new(format!(
            "graph `{}`   supervisor {}   {lat}   (q quits)",
            m.prefix,
            m.supervisor()
        ))
        .block(Block::default().borders(Borders::ALL).title("hexacue top")),
        area,
    );
}

/// The process table.
fn render_processes(f: &mut Frame, m: &Model, area: Rect) {
    let header = Row::new(vec![
        "process",
        "stage",
        "state",
        "fps",
        "in",
        "out",
        "misses",
        "lost",
        "latency ms",
        "max ms",
        "restarts",
    ])
    .style(Style::default().fg(Color::Yellow));
    let body: Vec<Row> = m
        .processes
        .iter()
        .map(|(name, p)| process_row(name, p))
        .collect();
    let widths = [
        Constraint::Length(11),
        Constraint::Length(10),
        Constraint::Length(9),
        Constraint::Length(6),
        Constraint::Length(8),
        Constraint::Length(8),
        Constraint::Length(7),
        Constraint::Length(6),
        Constraint::Length(11),
        Constraint::Length(8),
        Constraint::Length(8),
    ];
    f.render_widget(
        Table::new(body, widths)
            .header(header)
            .block(Block::default().borders(Borders::ALL).title("processes")),
        area,
    );
}

/// One process's row.
fn process_row(name: &str, p: &ProcRow) -> Row<'static> {
    let s = &p.status;
    Row::new(vec![
        name.to_string(),
        StageKind::from_code(s.stage)
            .map_or("?", |k| k.name())
            .to_string(),
        ProcessState::from_code(s.state)
            .map_or("?", |k| k.name())
            .to_string(),
        format!("{:.1}", p.fps),
        s.frames_in.to_string(),
        s.frames_out.to_string(),
        (s.deadline_misses + s.feedback_misses).to_string(),
        s.frames_lost.to_string(),
        format!("{:.3}", s.last_latency_ns as f64 * 1e-6),
        format!("{:.3}", s.max_latency_ns as f64 * 1e-6),
        p.restarts.to_string(),
    ])
}

/// Six leg bars against the length limits.
fn render_legs(f: &mut Frame, m: &Model, area: Rect) {
    let legs_area = Block::default().borders(Borders::ALL).title(format!(
        "legs (sent to the drives) between {:.3} and {:.3} m",
        m.leg_limits.0, m.leg_limits.1
    ));
    let inner = legs_area.inner(area);
    f.render_widget(legs_area, area);
    let bars = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(1); 6])
        .split(inner);
    for i in 0..6 {
        let l = m.legs.map_or(f64::NAN, |c| c.leg_length_m[i]);
        let (lo, hi) = m.leg_limits;
        let ratio = if l.is_finite() && hi > lo {
            ((l - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let color = if !(0.05..=0.95).contains(&ratio) {
            Color::Red
        } else {
            Color::Green
        };
        f.render_widget(
            Gauge::default()
                .ratio(ratio)
                .gauge_style(Style::default().fg(color))
                .label(format!("leg {} {:.4} m", i + 1, l)),
            bars[i],
        );
    }
}

/// The fuzzy tuner's inputs and outputs.
fn tuning_text(t: Option<&WashoutTuning>) -> String {
    match t {
        Some(t) => format!(
            "mode {}  generation {}\nDL {:.2} {:.2} {:.2}   AL {:.2} {:.2} {:.2}\nLFSF {:.2} {:.2} {:.2} m/s²\nω_HPFD {:.2} {:.2} {:.2}  ω_LPFD {:.2} {:.2}  ω_HPFθ {:.2} {:.2} {:.2} rad/s\nK {:.2} {:.2} {:.2}   tilt rate {:.2} deg/s",
            match t.mode {
                1 => "fixed",
                3 => "mpc",
                _ => "fuzzy",
            },
            t.params_generation,
            t.dl[0], t.dl[1], t.dl[2], t.al[0], t.al[1], t.al[2],
            t.lfsf_mps2[0], t.lfsf_mps2[1], t.lfsf_mps2[2],
            t.w_hpf_d_rad_s[0], t.w_hpf_d_rad_s[1], t.w_hpf_d_rad_s[2],
            t.w_lpf_d_rad_s[0], t.w_lpf_d_rad_s[1],
            t.w_hpf_theta_rad_s[0], t.w_hpf_theta_rad_s[1], t.w_hpf_theta_rad_s[2],
            t.k[0], t.k[1], t.k[2],
            t.tilt_rate_limit_rad_s.to_degrees(),
        ),
        None => "no washout tuning yet".into(),
    }
}

/// The topics `top` reads.
struct Sampler {
    graph: Graph,
    statuses: BTreeMap<String, FrameSubscriber<ProcessStatus>>,
    legs: FrameSubscriber<LegCommand>,
    tuning: FrameSubscriber<WashoutTuning>,
    feedback: FrameSubscriber<ServoFeedback>,
    last_fb_seq: Option<u64>,
}

impl Sampler {
    fn new(prefix: &str) -> Result<Sampler> {
        let graph = Graph::join(prefix, &format!("top{}", std::process::id()))?;
        Ok(Sampler {
            legs: FrameSubscriber::create_named(
                &graph,
                LegCommand::SERVICE,
                0,
                MONITOR_BUFFER,
                None,
            )?,
            tuning: FrameSubscriber::create_named(
                &graph,
                WashoutTuning::SERVICE,
                0,
                MONITOR_BUFFER,
                None,
            )?,
            feedback: FrameSubscriber::create_named(
                &graph,
                ServoFeedback::SERVICE,
                0,
                MONITOR_BUFFER,
                None,
            )?,
            statuses: BTreeMap::new(),
            last_fb_seq: None,
            graph,
        })
    }

    fn poll(&mut self, m: &mut Model) -> Result<()> {
        for name in self.graph.status_topic_names()? {
            if !self.statuses.contains_key(&name) {
                let s = FrameSubscriber::create_named(
                    &self.graph,
                    &status_service(&name),
                    1,
                    MONITOR_BUFFER,
                    None,
                )?;
                self.statuses.insert(name, s);
            }
        }
        let now = monotonic_ns();
        for (name, sub) in &mut self.statuses {
            let mut got = Vec::new();
            sub.drain(|f| got.push(f))?;
            for f in got {
                m.status(name, f.header.seq, f.value, now);
            }
        }
        if let Some(f) = self.legs.take_latest()? {
            m.legs = Some(f.value);
        }
        if let Some(f) = self.tuning.take_latest()? {
            m.tuning = Some(f.value);
        }
        let last = &mut self.last_fb_seq;
        let lat = &mut m.latencies_ns;
        self.feedback.drain(|f| {
            let h = f.header;
            if h.origin_time_ns != 0 && *last != Some(h.seq) {
                *last = Some(h.seq);
                lat.push_back(h.publish_time_ns.saturating_sub(h.origin_time_ns));
            }
        })?;
        while m.latencies_ns.len() > 500 {
            m.latencies_ns.pop_front();
        }
        Ok(())
    }
}

/// Run `hexacue top`.
pub fn top_command(args: &TopArgs) -> Result<i32> {
    validate_prefix(&args.prefix).map_err(|e| UsageError(e.to_string()))?;
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let cfg = Config::default();
    let rig = StewartPlatform::new(&cfg.kinematics).context("the platform")?;
    let mut model = Model {
        prefix: args.prefix.clone(),
        leg_limits: (rig.leg_min_m(), rig.leg_max_m()),
        ..Model::default()
    };
    let mut sampler = Sampler::new(&args.prefix)?;
    let period = Duration::from_millis(args.refresh_ms.max(20));
    if args.once {
        sampler.poll(&mut model)?;
        std::thread::sleep(period);
        sampler.poll(&mut model)?;
        let backend = ratatui::backend::TestBackend::new(120, 30);
        let mut term = ratatui::Terminal::new(backend)?;
        term.draw(|f| render(f, &model))?;
        println!("{}", screen_text(term.backend().buffer()));
        return Ok(0);
    }
    let mut term = ratatui::init();
    let result = (|| -> Result<()> {
        loop {
            sampler.poll(&mut model)?;
            term.draw(|f| render(f, &model))?;
            if ratatui::crossterm::event::poll(period)? {
                if let ratatui::crossterm::event::Event::Key(k) = ratatui::crossterm::event::read()?
                {
                    use ratatui::crossterm::event::{KeyCode, KeyModifiers};
                    if k.code == KeyCode::Char('q')
                        || (k.code == KeyCode::Char('c')
                            && k.modifiers.contains(KeyModifiers::CONTROL))
                    {
                        return Ok(());
                    }
                }
            }
        }
    })();
    ratatui::restore();
    result.map(|()| 0)
}

/// A test backend's buffer as lines of text.
pub fn screen_text(buf: &ratatui::buffer::Buffer) -> String {
    let area = buf.area;
    let mut s = String::new();
    for y in 0..area.height {
        for x in 0..area.width {
            s.push_str(buf[(x, y)].symbol());
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    #[test]
    fn the_screen_shows_processes_supervisor_legs_and_tuning() {
        let mut m = Model {
            prefix: "demo".into(),
            leg_limits: (0.5, 0.8),
            ..Model::default()
        };
        let kin = ProcessStatus {
            stage: StageKind::Kinematics.code(),
            state: ProcessState::Running.code(),
            supervisor_state: SupervisorState::Running.code(),
            frames_out: 0,
            ..ProcessStatus::default()
        };
        m.status("kinematics", 1, kin, 0);
        m.status(
            "kinematics",
            2,
            ProcessStatus {
                frames_out: 50,
                ..kin
            },
            1_000_000_000,
        );
        // A restarted washout: its status numbers start again.
        let wo = ProcessStatus {
            stage: StageKind::Washout.code(),
            state: ProcessState::Running.code(),
            deadline_misses: 3,
            ..ProcessStatus::default()
        };
        m.status("washout", 40, wo, 0);
        m.status("washout", 1, wo, 10);
        m.legs = Some(LegCommand {
            leg_length_m: [0.65, 0.66, 0.64, 0.79, 0.6, 0.65],
            ..LegCommand::default()
        });
        m.tuning = Some(WashoutTuning {
            mode: 2,
            params_generation: 3,
            k: [0.55, 0.5, 0.5],
            tilt_rate_limit_rad_s: 4f64.to_radians(),
            ..WashoutTuning::default()
        });
        m.latencies_ns = (1..=100).map(|k| k * 10_000).collect();
        let mut term = Terminal::new(TestBackend::new(120, 30)).expect("terminal");
        term.draw(|f| render(f, &m)).expect("draw");
        let text = screen_text(term.backend().buffer());
        assert!(text.contains("supervisor running"), "{text}");
        assert!(
            text.contains("p50 0.500 ms") && text.contains("max 1.000 ms"),
            "{text}"
        );
        assert!(
            text.contains("kinematics") && text.contains("50.0"),
            "fps: {text}"
        );
        let washout_line = text
            .lines()
            .find(|l| l.contains("washout "))
            .expect("washout row");
        let cells: Vec<&str> = washout_line
            .trim_matches(|c: char| c == '│' || c.is_whitespace())
            .split_whitespace()
            .collect();
        assert_eq!(cells.last(), Some(&"1"), "one restart: {washout_line}");
        assert!(text.contains("leg 4 0.7900 m"), "{text}");
        assert!(text.contains("mode fuzzy  generation 3"), "{text}");
        assert!(text.contains("tilt rate 4.00 deg/s"), "{text}");
    }
}
