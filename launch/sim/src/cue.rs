//! Cue-quality scores of rides ([`hexacue_analysis::scores`]) from a frame
//! table (a `hexacue sim --out` CSV or `hexacue export` of a recording), or
//! by running the chain on the built-in scenarios in both washout modes
//! (the table in docs/cueing.md, `hexacue sim --cue-table`).
//!
//! Vehicle: `f_x, f_y, f_z − g` and `w_x, w_y, w_z`. Platform: the felt
//! specific force `pf_x, pf_y, pf_z − g` and the Euler rates of the
//! commanded pose (`roll_rad`, `pitch_rad`, `yaw_rad`, backward
//! differences): the washout's cue, before the drives. Workspace: the legs
//! of the washout's pose (`leg1_m` … `leg6_m`).

use anyhow::{anyhow, Context, Result};
use hexacue_analysis::scores::{leg_usage, rates, score, CueScores, Motion, Vestibular, CHANNELS};
use hexacue_analysis::table::Table;
use hexacue_common::config::washout::WashoutMode;
use hexacue_common::config::Config;
use hexacue_common::constants::{FRAME_PERIOD_S, GRAVITY_MPS2};
use hexacue_common::Pose;
use hexacue_input::Scenario;
use hexacue_kinematics::StewartPlatform;

use crate::chain::{Chain, FrameRecord};
use crate::record::{COLUMNS, SERVO_COLUMNS};
use crate::summary::Summary;

/// The frame table of `records` (the `hexacue sim --out` columns).
pub fn table_of(records: &[FrameRecord]) -> Table {
    let servo = records.first().is_some_and(|r| r.servo.is_some());
    let mut t = Table::default();
    for (name, get) in COLUMNS {
        t.set(name, records.iter().map(get).collect());
    }
    if servo {
        for (name, get) in SERVO_COLUMNS {
            t.set(
                name,
                records
                    .iter()
                    .map(|r| get(&r.servo.unwrap_or_default()))
                    .collect(),
            );
        }
    }
    t
}

/// The columns the cue scores read ([`motions`], [`workspace`]).
pub const CUE_COLUMNS: [&str; 18] = [
    "f_x",
    "f_y",
    "f_z",
    "w_x",
    "w_y",
    "w_z",
    "pf_x",
    "pf_y",
    "pf_z",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "leg1_m",
    "leg2_m",
    "leg3_m",
    "leg4_m",
    "leg5_m",
    "leg6_m",
];

/// Keeps, frame by frame, only the [`CUE_COLUMNS`] of a ride (144 bytes a
/// frame instead of the whole [`FrameRecord`]: a 1-hour ride is 26 MB, not
/// 280 MB), for [`scores_of`] at the end.
#[derive(Debug, Default)]
pub struct CueColumns {
    cols: [Vec<f64>; 18],
}

impl CueColumns {
    /// Room for `frames` frames.
    pub fn with_capacity(frames: usize) -> CueColumns {
        CueColumns {
            cols: std::array::from_fn(|_| Vec::with_capacity(frames)),
        }
    }

    /// Keep one frame.
    pub fn push(&mut self, r: &FrameRecord) {
        let m = &r.motion;
        let w = &r.washout;
        let p = &w.pose;
        let v = [
            m.specific_force_mps2[0],
            m.specific_force_mps2[1],
            m.specific_force_mps2[2],
            m.angular_velocity_rad_s[0],
            m.angular_velocity_rad_s[1],
            m.angular_velocity_rad_s[2],
            w.platform_specific_force_mps2[0],
            w.platform_specific_force_mps2[1],
            w.platform_specific_force_mps2[2],
            p.roll_rad,
            p.pitch_rad,
            p.yaw_rad,
            r.legs_m[0],
            r.legs_m[1],
            r.legs_m[2],
            r.legs_m[3],
            r.legs_m[4],
            r.legs_m[5],
        ];
        for (c, x) in self.cols.iter_mut().zip(v) {
            c.push(x);
        }
    }

    /// The frame table of those columns.
    pub fn into_table(self) -> Table {
        let mut t = Table::default();
        for (name, c) in CUE_COLUMNS.iter().zip(self.cols) {
            t.set(name, c);
        }
        t
    }
}

fn col(t: &Table, name: &str) -> Result<Vec<f64>> {
    t.col(name)
        .map(|c| {
            c.iter()
                .map(|v| if v.is_finite() { *v } else { 0.0 })
                .collect()
        })
        .ok_or_else(|| anyhow!("the table has no column `{name}`"))
}

/// Vehicle and platform motion of a frame table.
pub fn motions(t: &Table) -> Result<(Motion, Motion)> {
    let g = |mut v: Vec<f64>| {
        v.iter_mut().for_each(|x| *x -= GRAVITY_MPS2);
        v
    };
    let vehicle = Motion([
        col(t, "f_x")?,
        col(t, "f_y")?,
        g(col(t, "f_z")?),
        col(t, "w_x")?,
        col(t, "w_y")?,
        col(t, "w_z")?,
    ]);
    let platform = Motion([
        col(t, "pf_x")?,
        col(t, "pf_y")?,
        g(col(t, "pf_z")?),
        rates(&col(t, "roll_rad")?, FRAME_PERIOD_S),
        rates(&col(t, "pitch_rad")?, FRAME_PERIOD_S),
        rates(&col(t, "yaw_rad")?, FRAME_PERIOD_S),
    ]);
    Ok((vehicle, platform))
}

/// Per-frame leg usage of the washout's pose.
pub fn workspace(t: &Table, cfg: &Config) -> Result<Vec<f64>> {
    let rig = StewartPlatform::new(&cfg.kinematics).context("the platform from [kinematics]")?;
    let neutral = rig.inverse(&Pose::NEUTRAL);
    let legs: Vec<Vec<f64>> = (1..=6)
        .map(|i| col(t, &format!("leg{i}_m")))
        .collect::<Result<_>>()?;
    let rows: Vec<[f64; 6]> = (0..t.len())
        .map(|k| std::array::from_fn(|i| legs[i][k]))
        .collect();
    Ok(leg_usage(&rows, &neutral, rig.leg_min_m(), rig.leg_max_m()))
}

/// Every score of a frame table.
pub fn scores_of(t: &Table, cfg: &Config) -> Result<CueScores> {
    let (v, p) = motions(t)?;
    Ok(score(
        &Vestibular::default(),
        &v,
        &p,
        &workspace(t, cfg)?,
        FRAME_PERIOD_S,
    ))
}

/// Run `scenario` through the chain (ideal drives: the scores are of the
/// washout's cue) for its own length.
pub fn simulate(cfg: &Config, scenario: &str) -> Result<(Vec<FrameRecord>, Summary)> {
    let sc = Scenario::parse(scenario, cfg)?;
    let frames = (sc.duration_s() / FRAME_PERIOD_S).round().max(1.0) as usize;
    let mut chain = Chain::new(cfg, sc)?;
    let mut summary = Summary::new(chain.platform(), cfg);
    let mut records = Vec::with_capacity(frames);
    for _ in 0..frames {
        let r = chain.step();
        summary.add(&r);
        records.push(r);
    }
    summary.finish(chain.supervisor(), chain.motion_rejected());
    Ok((records, summary))
}

/// One row of the fixed / fuzzy / mpc table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    /// Scenario.
    pub scenario: String,
    /// `fixed`, `fuzzy` or `mpc`.
    pub mode: String,
    /// Its scores.
    pub scores: CueScores,
    /// Frames in which the washout's command broke a limit (before the
    /// supervisor).
    pub limit_frames: u64,
    /// Frames in which the supervisor's filter changed the command.
    pub interventions: u64,
}

/// The built-in scenarios scored.
pub const BUILTINS: [&str; 4] = [
    "builtin:figure6",
    "builtin:sine",
    "builtin:step",
    "builtin:random:1234",
];

/// Score every built-in scenario in every mode with `cfg` otherwise.
pub fn builtin_rows(cfg: &Config) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for sc in BUILTINS {
        for (mode, wm) in [
            ("fixed", WashoutMode::Fixed),
            ("fuzzy", WashoutMode::Fuzzy),
            ("mpc", WashoutMode::Mpc),
        ] {
            let mut c = cfg.clone();
            c.washout.mode = wm;
            let (records, summary) = simulate(&c, sc)?;
            rows.push(Row {
                scenario: sc.trim_start_matches("builtin:").to_string(),
                mode: mode.to_string(),
                scores: scores_of(&table_of(&records), &c)?,
                limit_frames: summary.limits.any,
                interventions: summary.supervisor.interventions,
            });
        }
    }
    Ok(rows)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

/// The rows as a Markdown table: fitness, Σ RMS, per channel RMS /
/// correlation / delay, false cues, workspace, limit frames.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scenario | mode | fitness 1/ΣRMS | ΣRMS | RMS f_x f_y f_z (m/s²) | RMS roll pitch yaw (deg/s) | corr f_x f_y / roll yaw | delay f_x f_y (s) | false cues | peak / RMS leg use | limit frames |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let c = &r.scores.channels;
        s.push_str(&format!(
            "| {} | {} | {:.3} | {:.4} | {:.3} {:.3} {:.3} | {:.2} {:.2} {:.2} | {} {} / {} {} | {} {} | {} | {:.0} % / {:.0} % | {} |\n",
            r.scenario,
            r.mode,
            r.scores.fitness,
            r.scores.sum_rms,
            c[0].rms_error,
            c[1].rms_error,
            c[2].rms_error,
            c[3].rms_error.to_degrees(),
            c[4].rms_error.to_degrees(),
            c[5].rms_error.to_degrees(),
            opt(c[0].correlation, 2),
            opt(c[1].correlation, 2),
            opt(c[3].correlation, 2),
            opt(c[5].correlation, 2),
            opt(c[0].delay_s, 2),
            opt(c[1].delay_s, 2),
            r.scores.false_cues(),
            100.0 * r.scores.workspace_peak,
            100.0 * r.scores.workspace_rms,
            r.limit_frames,
        ));
    }
    s
}

/// Short text of one ride's scores (the `hexacue sim` summary).
pub fn describe(s: &CueScores) -> String {
    let mut out = format!(
        "cue quality (vestibular models, platform vs vehicle): fitness 1/ΣRMS {:.2} (ΣRMS {:.4}), {} false cues, leg use peak {:.0} % RMS {:.0} %\n",
        s.fitness,
        s.sum_rms,
        s.false_cues(),
        100.0 * s.workspace_peak,
        100.0 * s.workspace_rms
    );
    for (name, c) in CHANNELS.iter().zip(&s.channels) {
        out.push_str(&format!(
            "  {name:<8} RMS {:.4} peak {:.4} corr {} delay {} s false cues {} ({:.2} s)\n",
            c.rms_error,
            c.peak_error,
            opt(c.correlation, 3),
            opt(c.delay_s, 2),
            c.false_cues,
            c.false_cue_s
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kept_columns_equal_the_full_table_and_give_the_same_scores() {
        let cfg = Config::default();
        let (records, _) = simulate(&cfg, "builtin:figure6").expect("ride");
        let full = table_of(&records[..600]);
        let mut kept = CueColumns::with_capacity(600);
        for r in &records[..600] {
            kept.push(r);
        }
        let kept = kept.into_table();
        for name in CUE_COLUMNS {
            assert_eq!(kept.col(name), full.col(name), "{name}");
        }
        let a = scores_of(&full, &cfg).expect("scores");
        let b = scores_of(&kept, &cfg).expect("scores");
        assert_eq!(a.sum_rms, b.sum_rms);
        assert_eq!(a.workspace_peak, b.workspace_peak);
    }

    /// The felt force in the frame table (`pf_*`, what the scores, plots and
    /// recordings use) is that of the pose commanded, rebuilt here from the
    /// pose columns alone, on a ride where the workspace stage scales and
    /// brakes the filters' pose (fuzzy `builtin:random:1234`).
    #[test]
    fn the_felt_force_is_that_of_the_commanded_pose_where_the_workspace_stage_acts() {
        let mut cfg = Config::default();
        cfg.washout.mode = WashoutMode::Fuzzy;
        let (records, _) = simulate(&cfg, "builtin:random:1234").expect("ride");
        let scaled = records
            .iter()
            .filter(|r| r.washout.workspace.scale < 0.999)
            .count();
        let limited = records
            .iter()
            .filter(|r| r.washout.workspace.limited)
            .count();
        assert!(scaled > 100, "the stage scaled {scaled} frames");
        let t = table_of(&records);
        let c = |n: &str| t.col(n).expect(n).to_vec();
        let (x, y, z) = (c("x_m"), c("y_m"), c("z_m"));
        let (roll, pitch, yaw) = (c("roll_rad"), c("pitch_rad"), c("yaw_rad"));
        let pf = [c("pf_x"), c("pf_y"), c("pf_z")];
        let dt = FRAME_PERIOD_S;
        let (mut err, mut norm) = (0.0_f64, 0.0_f64);
        for k in 2..t.len() {
            let d2 = |v: &[f64]| (v[k] - 2.0 * v[k - 1] + v[k - 2]) / (dt * dt);
            let a = nalgebra::Vector3::new(d2(&x), d2(&y), d2(&z) + GRAVITY_MPS2);
            let pose = Pose {
                roll_rad: roll[k],
                pitch_rad: pitch[k],
                yaw_rad: yaw[k],
                ..Pose::NEUTRAL
            };
            let f = pose.rotation().inverse() * a;
            for i in 0..3 {
                err = err.max((f[i] - pf[i][k]).abs());
                norm = norm.max(pf[i][k].abs());
            }
        }
        assert!(
            err <= 1e-9 * norm.max(1.0),
            "largest difference {err} m/s² ({scaled} frames scaled, {limited} braked)"
        );
    }
}
