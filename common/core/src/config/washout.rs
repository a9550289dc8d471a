//! `[washout]` section: classical washout (scale, high-pass/double
//! integration, low-pass tilt coordination, rotational high-pass) and the
//! fuzzy tuner that adjusts it in real time (Song, Jung & Ko, §4–§5).
//!
//! The fuzzy rule language (`washout.fuzzy.rules`) is defined here too, so
//! that `validate` rejects a bad rule with its index and text; the washout
//! crate compiles the parsed rules into a fixed-size table. Equations,
//! defaults and their sources: `docs/washout.md`.

use serde::{Deserialize, Serialize};

use super::{check, check_all, check_range, ConfigError};

/// `washout.mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WashoutMode {
    /// Classical baseline: the configured cutoffs, scale and tilt-rate limit.
    Fixed,
    /// The fuzzy tuner sets the cutoffs, the scale and the tilt-rate limit
    /// within `washout.fuzzy.outputs`.
    Fuzzy,
    /// Model-predictive cueing (`[washout.mpc]`); the classical filters
    /// (fixed parameters) run alongside and give a frame whose solve fails.
    Mpc,
}

/// `[washout]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WashoutConfig {
    /// `"fixed"`, `"fuzzy"` or `"mpc"`.
    pub mode: WashoutMode,
    /// Translational channel (specific-force high-pass, double integration).
    pub translational: TranslationalConfig,
    /// Tilt coordination (specific-force low-pass, asin, rate limit).
    pub tilt: TiltConfig,
    /// Rotational channel (angular-rate high-pass, integration).
    pub rotational: RotationalConfig,
    /// Fuzzy tuner: membership functions, output ranges, rules.
    pub fuzzy: FuzzyConfig,
    /// The last stage: workspace and leg limits.
    pub workspace: super::workspace::WorkspaceConfig,
    /// Model-predictive mode (`mode = "mpc"`).
    #[serde(default)]
    pub mpc: super::mpc::MpcConfig,
}

/// `[washout.translational]`, arrays per axis `[x, y, z]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslationalConfig {
    /// 2: `s²/(s²+2ζωs+ω²)` (the paper's eq. 2); 3: that times the return
    /// filter `s/(s+ω_b)`, so a sustained acceleration returns the platform
    /// to neutral.
    pub order: u8,
    /// High-pass cutoff ω_n, rad/s (fixed mode; the fuzzy tuner's ω_HPFD
    /// replaces it).
    pub omega_rad_s: [f64; 3],
    /// High-pass damping ratio ζ.
    pub zeta: [f64; 3],
    /// Scale K on the specific force (fixed mode), applied before the split
    /// into the high-pass and the tilt channel.
    pub scale: [f64; 3],
    /// Return-filter cutoff ω_b, rad/s (order 3 only).
    pub return_omega_rad_s: [f64; 3],
}

/// `[washout.tilt]`, arrays per axis `[x, y]` of the specific force
/// (`x` drives pitch, `y` drives roll).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiltConfig {
    /// Low-pass cutoff ω_L, rad/s (fixed mode; fuzzy ω_LPFD replaces it).
    pub omega_rad_s: [f64; 2],
    /// Low-pass damping ratio ζ_L.
    pub zeta: [f64; 2],
    /// Tilt-rate limit on roll and pitch after the asin, deg/s (fixed mode).
    pub rate_limit_deg_s: f64,
    /// Largest tilt angle: the asin argument is clamped to ±sin(this), deg.
    pub max_tilt_deg: f64,
}

/// `[washout.rotational]`, arrays per axis `[roll, pitch, yaw]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationalConfig {
    /// First-order high-pass cutoff on the angular rate, rad/s (fixed mode;
    /// fuzzy ω_HPFθ replaces it).
    pub omega_rad_s: [f64; 3],
    /// Scale on the angular rate.
    pub scale: [f64; 3],
}

/// `[washout.fuzzy]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyConfig {
    /// Cutoff of the first-order low-pass that estimates the low-frequency
    /// specific force (LFSF input) from the unscaled specific force
    /// (gravity removed), rad/s, `[x, y, z]`.
    pub lfsf_omega_rad_s: [f64; 3],
    /// Peaks of the triangular sets VF, F, M, N, VN of the normalised
    /// translational margin DL (1 = at neutral/far, 0 = at the limit);
    /// strictly decreasing.
    pub dl_centres: [f64; 5],
    /// Peaks of VF, F, M, N, VN of the normalised angular margin AL;
    /// strictly decreasing.
    pub al_centres: [f64; 5],
    /// Peaks of VS, S, M, B, VB of the LFSF magnitude, m/s²; strictly
    /// increasing.
    pub lfsf_centres_mps2: [f64; 5],
    /// Output ranges.
    pub outputs: FuzzyOutputs,
    /// Rules, `"if DL_x is VN then w_hpf_d_x is VB"`; conditions joined by
    /// `and` (minimum). See [`parse_rule`] for the vocabulary.
    pub rules: Vec<String>,
}

/// `[washout.fuzzy.outputs]`: the range each tuned parameter moves in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyOutputs {
    /// ω_HPFD, translational high-pass cutoff, rad/s, `[x, y, z]`.
    pub w_hpf_d_rad_s: Range3,
    /// ω_LPFD, tilt low-pass cutoff, rad/s, `[x, y]`.
    pub w_lpf_d_rad_s: Range2,
    /// ω_HPFθ, rotational high-pass cutoff, rad/s, `[roll, pitch, yaw]`.
    pub w_hpf_theta_rad_s: Range3,
    /// K, specific-force scale, `[x, y, z]`.
    pub k: Range3,
    /// Tilt-rate limit, deg/s.
    pub tilt_rate_limit_deg_s: Range1,
}

/// `{ min = [..], max = [..], set_fractions = [..] }` per axis x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range3 {
    /// Lower end (set VS at fraction 0).
    pub min: [f64; 3],
    /// Upper end (set VB at fraction 1).
    pub max: [f64; 3],
    /// Where the output sets VS, S, M, B, VB sit in the range
    /// (`min + fraction·(max − min)`); strictly increasing within [0, 1].
    pub set_fractions: [f64; 5],
}

/// `{ min = [..], max = [..], set_fractions = [..] }` per axis x, y.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range2 {
    /// Lower end.
    pub min: [f64; 2],
    /// Upper end.
    pub max: [f64; 2],
    /// Where the output sets VS … VB sit in the range.
    pub set_fractions: [f64; 5],
}

/// `{ min = .., max = .., set_fractions = [..] }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range1 {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
    /// Where the output sets VS … VB sit in the range.
    pub set_fractions: [f64; 5],
}

impl Default for WashoutConfig {
    fn default() -> Self {
        WashoutConfig {
            // The paper's contribution (§5); "fixed" is the classical baseline.
            mode: WashoutMode::Fuzzy,
            translational: TranslationalConfig {
                // 2nd order: the paper's eq. 2 (order 3, the FSX-driven
                // rig's return filter, is the option).
                order: 2,
                // ω_n 4.0 as the FSX-driven rig's y, z; x raised from its
                // (and the JAXA washout's) 2.5 so that the ±3 m/s² step of
                // the paper's Fig. 14 keeps every leg of the default rig
                // inside its stroke in fixed mode (2.5 swings x by 0.32 m).
                // y raised to 5: order 2 has no return filter, so a steady
                // turn holds y at K·a_y/ω²; at 4 rad/s the figure6 ride's
                // 2.3 m/s² turns hold 74 mm, which with that turn's 11° yaw
                // and 7° roll leaves a leg 2.7 mm from its limit (inside the
                // supervisor's 5 mm margin); 5 rad/s holds 47 mm (13.6 mm).
                omega_rad_s: [4.0, 5.0, 4.0],
                // ζ = 1: all three public sets (s²/(s+ω)² is ζ = 1).
                zeta: [1.0, 1.0, 1.0],
                // K = 0.5: with ω_n = 4 a ±3 m/s² step then holds x at
                // K·a/ω² ≈ ±0.094 m, inside the ≈ ±0.17 m single-axis
                // strokes of the default rig (step test in docs/washout.md).
                scale: [0.5, 0.5, 0.5],
                // ω_b = ω_n/10, the project's reference rule for the return
                // filter (the FSX-driven rig: 0.4 for ω_n 4).
                return_omega_rad_s: [0.4, 0.4, 0.4],
            },
            tilt: TiltConfig {
                // FSX-driven rig: 5 (x), 8 (y) rad/s, ζ = 1.
                omega_rad_s: [5.0, 8.0],
                zeta: [1.0, 1.0],
                // Paper: 1–5 deg/s; 3 deg/s the usual figure.
                rate_limit_deg_s: 3.0,
                // Below the ±20° single-axis roll/pitch of the default rig,
                // leaving room for the rotational channel.
                max_tilt_deg: 12.0,
            },
            rotational: RotationalConfig {
                // FSX-driven rig: 1.0 rad/s (roll, pitch). Yaw 1.5: measured on
                // seeded random rides (docs/washout.md, yaw cueing), the cutoff
                // keeps a 0.62 correlation with the bicycle's yaw rate at a
                // 99th-percentile excursion of 8.9° with the scale below.
                omega_rad_s: [1.0, 1.0, 1.5],
                // Roll 0.3: the channel sees the bicycle's lean rate, and a
                // lean swing of ±35° at scale 1 needs ±30° of roll (the default
                // rig has ±16.7° alone); pitch 1 (the road's, 0 on level
                // ground); yaw 0.2 (bicycle yaw rates of 1–2 rad/s in a turn:
                // peak yaw 10.8° on the random rides, docs/washout.md).
                scale: [0.3, 1.0, 0.2],
            },
            fuzzy: FuzzyConfig::default(),
            workspace: super::workspace::WorkspaceConfig::default(),
            mpc: super::mpc::MpcConfig::default(),
        }
    }
}

/// Output sets evenly spread over a range.
const EVEN: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

impl Default for FuzzyConfig {
    fn default() -> Self {
        FuzzyConfig {
            // Same cutoffs as the tilt low-pass (FSX rig 5 / 8 rad/s); z as x.
            lfsf_omega_rad_s: [5.0, 8.0, 5.0],
            // Margins: VF at neutral (1), M at half the stroke left, VN at
            // 10 % left; denser near the limit, where the tuning matters.
            dl_centres: [1.0, 0.75, 0.5, 0.3, 0.1],
            al_centres: [1.0, 0.75, 0.5, 0.3, 0.1],
            // Chosen from the cue-quality scores (docs/cueing.md): a
            // bicycle's steady turn (≈ 2.3 m/s² on figure6) sits between M
            // and B, hard braking (≈ 3 m/s², the Fig. 14 step) at B, the
            // paper's tilt ceiling 0.5 g above VB. (Was 0, 0.5, 1, 2, 3:
            // every turn then counted as VB and got the smallest K, which
            // cost the ride more perceived error than the faster tilt won.)
            lfsf_centres_mps2: [0.0, 1.5, 2.5, 3.0, 4.0],
            outputs: FuzzyOutputs {
                // Far from the limit down to 0.3× the fixed ω_n (4 rad/s),
                // near it up to 2×; M (fraction 0.3) ≈ 3.2 rad/s, just
                // below the fixed value, so half the stroke left tunes
                // about like the classical filter.
                w_hpf_d_rad_s: Range3 {
                    min: [1.2, 1.2, 1.2],
                    max: [8.0, 8.0, 8.0],
                    set_fractions: [0.0, 0.1, 0.3, 0.6, 1.0],
                },
                // Tilt low-pass: the fixed 5 / 8 rad/s (FSX rig) at M.
                w_lpf_d_rad_s: Range2 {
                    min: [2.0, 3.0],
                    max: [8.0, 13.0],
                    set_fractions: EVEN,
                },
                // Rotational: the fixed 1 rad/s at M of 0.4 … 3.
                w_hpf_theta_rad_s: Range3 {
                    // Yaw 1 … 4 rad/s: M ≈ 1.7, near the fixed 1.5 (yaw cueing).
                    min: [0.4, 0.4, 1.0],
                    max: [3.0, 3.0, 4.0],
                    set_fractions: [0.0, 0.1, 0.23, 0.5, 1.0],
                },
                // §5.2: K large for small LFSF, smaller for large LFSF; the
                // fixed 0.5 at M.
                k: Range3 {
                    min: [0.3, 0.3, 0.3],
                    max: [0.7, 0.7, 0.7],
                    set_fractions: EVEN,
                },
                // Within the paper's 1–5 deg/s (§4, §5.2): VS the fixed
                // 3 deg/s for a small LFSF, so the tilt never returns slower
                // than the classical filter's (the paper's "returns
                // faster"); VB the paper's 5 deg/s ceiling. (Was 2 … 5: the
                // 2 deg/s return lost the step claim and the scores.)
                tilt_rate_limit_deg_s: Range1 {
                    min: 3.0,
                    max: 5.0,
                    set_fractions: [0.0, 0.2, 1.0 / 3.0, 2.0 / 3.0, 1.0],
                },
            },
            rules: default_rules(),
        }
    }
}

/// Table 1 of the paper, one rule per cell, per axis.
pub fn default_rules() -> Vec<String> {
    let margin = ["VF", "F", "M", "N", "VN"];
    let size = ["VS", "S", "M", "B", "VB"];
    let mut rules = Vec::new();
    // DL → ω_HPFD: VF→VS, F→S, M→M, N→B, VN→VB.
    for axis in ["x", "y", "z"] {
        for (i, set) in margin.iter().enumerate() {
            rules.push(format!(
                "if DL_{axis} is {set} then w_hpf_d_{axis} is {}",
                size[i]
            ));
        }
    }
    // AL → ω_LPFD: VF→VB … VN→VS (pitch margin drives the x low-pass,
    // roll margin the y low-pass: x tilts pitch, y tilts roll).
    for (al, out) in [("pitch", "x"), ("roll", "y")] {
        for (i, set) in margin.iter().enumerate() {
            rules.push(format!(
                "if AL_{al} is {set} then w_lpf_d_{out} is {}",
                size[4 - i]
            ));
        }
    }
    // AL → ω_HPFθ: VF→VS … VN→VB.
    for (al, out) in [("roll", "x"), ("pitch", "y"), ("yaw", "z")] {
        for (i, set) in margin.iter().enumerate() {
            rules.push(format!(
                "if AL_{al} is {set} then w_hpf_theta_{out} is {}",
                size[i]
            ));
        }
    }
    // LFSF → tilt-rate limit: VS→VS … VB→VB (horizontal magnitude).
    for set in size {
        rules.push(format!("if LFSF_xy is {set} then tilt_rate_limit is {set}"));
    }
    // LFSF → K: VS→B, S→B, M→M, B→S, VB→S.
    let k_sets = ["B", "B", "M", "S", "S"];
    for axis in ["x", "y", "z"] {
        for (i, set) in size.iter().enumerate() {
            rules.push(format!(
                "if LFSF_{axis} is {set} then k_{axis} is {}",
                k_sets[i]
            ));
        }
    }
    rules
}

impl WashoutConfig {
    /// Check every value against what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let t = &self.translational;
        check(
            "washout.translational.order",
            t.order,
            matches!(t.order, 2 | 3),
            "2 or 3",
        )?;
        check_all(
            "washout.translational.omega_rad_s",
            &t.omega_rad_s,
            OMEGA_MIN,
            OMEGA_MAX,
        )?;
        check_all("washout.translational.zeta", &t.zeta, ZETA_MIN, ZETA_MAX)?;
        check_all("washout.translational.scale", &t.scale, 0.0, 2.0)?;
        check_all(
            "washout.translational.return_omega_rad_s",
            &t.return_omega_rad_s,
            OMEGA_MIN,
            OMEGA_MAX,
        )?;
        let tl = &self.tilt;
        check_all(
            "washout.tilt.omega_rad_s",
            &tl.omega_rad_s,
            OMEGA_MIN,
            OMEGA_MAX,
        )?;
        check_all("washout.tilt.zeta", &tl.zeta, ZETA_MIN, ZETA_MAX)?;
        check_range(
            "washout.tilt.rate_limit_deg_s",
            tl.rate_limit_deg_s,
            0.01,
            90.0,
        )?;
        check_range("washout.tilt.max_tilt_deg", tl.max_tilt_deg, 0.1, 90.0)?;
        let r = &self.rotational;
        check_all(
            "washout.rotational.omega_rad_s",
            &r.omega_rad_s,
            OMEGA_MIN,
            OMEGA_MAX,
        )?;
        check_all("washout.rotational.scale", &r.scale, 0.0, 2.0)?;
        self.fuzzy.validate()?;
        self.mpc.validate()?;
        self.workspace.validate()
    }
}

/// Smallest cutoff accepted, rad/s (a 63 s time constant).
pub const OMEGA_MIN: f64 = 0.016;
/// Largest cutoff accepted, rad/s (≈ 1/3 of the 50 Hz Nyquist rate).
pub const OMEGA_MAX: f64 = 50.0;
/// Smallest damping ratio accepted.
pub const ZETA_MIN: f64 = 0.05;
/// Largest damping ratio accepted.
pub const ZETA_MAX: f64 = 3.0;
/// Most rules in `washout.fuzzy.rules` (the compiled table is fixed-size).
pub const MAX_RULES: usize = 128;
/// Most `and`-joined conditions in one rule.
pub const MAX_CONDITIONS: usize = 4;

impl FuzzyConfig {
    /// Check every value against what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_all(
            "washout.fuzzy.lfsf_omega_rad_s",
            &self.lfsf_omega_rad_s,
            OMEGA_MIN,
            OMEGA_MAX,
        )?;
        monotonic(
            "washout.fuzzy.dl_centres",
            &self.dl_centres,
            false,
            0.0,
            1.0,
        )?;
        monotonic(
            "washout.fuzzy.al_centres",
            &self.al_centres,
            false,
            0.0,
            1.0,
        )?;
        monotonic(
            "washout.fuzzy.lfsf_centres_mps2",
            &self.lfsf_centres_mps2,
            true,
            0.0,
            100.0,
        )?;
        let o = &self.outputs;
        let key = "washout.fuzzy.outputs";
        let w = (OMEGA_MIN, OMEGA_MAX);
        let r = &o.w_hpf_d_rad_s;
        range(
            &format!("{key}.w_hpf_d_rad_s"),
            &r.min,
            &r.max,
            w,
            &r.set_fractions,
        )?;
        let r = &o.w_lpf_d_rad_s;
        range(
            &format!("{key}.w_lpf_d_rad_s"),
            &r.min,
            &r.max,
            w,
            &r.set_fractions,
        )?;
        let r = &o.w_hpf_theta_rad_s;
        range(
            &format!("{key}.w_hpf_theta_rad_s"),
            &r.min,
            &r.max,
            w,
            &r.set_fractions,
        )?;
        let r = &o.k;
        range(
            &format!("{key}.k"),
            &r.min,
            &r.max,
            (0.0, 2.0),
            &r.set_fractions,
        )?;
        let r = &o.tilt_rate_limit_deg_s;
        range(
            &format!("{key}.tilt_rate_limit_deg_s"),
            &[r.min],
            &[r.max],
            (0.01, 90.0),
            &r.set_fractions,
        )?;
        check(
            "washout.fuzzy.rules",
            format!("{} rules", self.rules.len()),
            self.rules.len() <= MAX_RULES,
            &format!("at most {MAX_RULES} rules"),
        )?;
        for (i, text) in self.rules.iter().enumerate() {
            parse_rule(text).map_err(|why| {
                ConfigError::invalid(
                    &format!("washout.fuzzy.rules[{i}]"),
                    format!("\"{text}\""),
                    why,
                )
            })?;
        }
        Ok(())
    }

    /// Every rule parsed (call after [`FuzzyConfig::validate`]).
    pub fn parsed_rules(&self) -> Result<Vec<FuzzyRule>, ConfigError> {
        self.rules
            .iter()
            .enumerate()
            .map(|(i, text)| {
                parse_rule(text).map_err(|why| {
                    ConfigError::invalid(
                        &format!("washout.fuzzy.rules[{i}]"),
                        format!("\"{text}\""),
                        why,
                    )
                })
            })
            .collect()
    }
}

/// Each value within `[lo, hi]` and strictly increasing (or decreasing).
fn monotonic(
    key: &str,
    v: &[f64; 5],
    increasing: bool,
    lo: f64,
    hi: f64,
) -> Result<(), ConfigError> {
    check_all(key, v, lo, hi)?;
    for i in 1..v.len() {
        let ok = if increasing {
            v[i] > v[i - 1]
        } else {
            v[i] < v[i - 1]
        };
        let order = if increasing { "greater" } else { "less" };
        check(
            &format!("{key}[{i}]"),
            v[i],
            ok,
            &format!("strictly {order} than {key}[{}] = {}", i - 1, v[i - 1]),
        )?;
    }
    Ok(())
}

/// `min[i] < max[i]`, both within `[lo, hi]`; set fractions strictly
/// increasing within `[0, 1]`.
fn range(
    key: &str,
    min: &[f64],
    max: &[f64],
    (lo, hi): (f64, f64),
    fractions: &[f64; 5],
) -> Result<(), ConfigError> {
    let idx = |i: usize| {
        if min.len() > 1 {
            format!("[{i}]")
        } else {
            String::new()
        }
    };
    for i in 0..min.len() {
        check_range(&format!("{key}.min{}", idx(i)), min[i], lo, hi)?;
        check_range(&format!("{key}.max{}", idx(i)), max[i], lo, hi)?;
        check(
            &format!("{key}.max{}", idx(i)),
            max[i],
            max[i] > min[i],
            &format!("greater than {key}.min{} = {}", idx(i), min[i]),
        )?;
    }
    monotonic(&format!("{key}.set_fractions"), fractions, true, 0.0, 1.0)
}

// ---------------------------------------------------------------- rules

/// Fuzzy input variables (index order of the compiled table).
pub const FUZZY_INPUTS: [&str; 10] = [
    "DL_x", "DL_y", "DL_z", "AL_roll", "AL_pitch", "AL_yaw", "LFSF_x", "LFSF_y", "LFSF_z",
    "LFSF_xy",
];
/// Fuzzy output variables (index order of the compiled table).
pub const FUZZY_OUTPUTS: [&str; 12] = [
    "w_hpf_d_x",
    "w_hpf_d_y",
    "w_hpf_d_z",
    "w_lpf_d_x",
    "w_lpf_d_y",
    "w_hpf_theta_x",
    "w_hpf_theta_y",
    "w_hpf_theta_z",
    "k_x",
    "k_y",
    "k_z",
    "tilt_rate_limit",
];
/// Sets of the margin inputs DL and AL, index 0..5.
pub const MARGIN_SETS: [&str; 5] = ["VF", "F", "M", "N", "VN"];
/// Sets of LFSF and of every output, index 0..5.
pub const SIZE_SETS: [&str; 5] = ["VS", "S", "M", "B", "VB"];

/// Index of the first LFSF input in [`FUZZY_INPUTS`] (inputs before it are
/// margins with [`MARGIN_SETS`]).
pub const FIRST_LFSF_INPUT: usize = 6;

/// Alternative spellings accepted for inputs and outputs.
const INPUT_ALIASES: [(&str, usize); 4] = [("AL_x", 3), ("AL_y", 4), ("AL_z", 5), ("LFSF", 9)];
const OUTPUT_ALIASES: [(&str, usize); 4] = [
    ("w_hpf_theta_roll", 5),
    ("w_hpf_theta_pitch", 6),
    ("w_hpf_theta_yaw", 7),
    ("tilt_rate_limit_deg_s", 11),
];

/// One parsed rule: `if in₀ is s₀ and … then out is s`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FuzzyRule {
    /// `(input index in FUZZY_INPUTS, set index 0..5)`, 1..=MAX_CONDITIONS.
    pub conditions: Vec<(usize, usize)>,
    /// Output index in [`FUZZY_OUTPUTS`].
    pub output: usize,
    /// Output set index in [`SIZE_SETS`].
    pub output_set: usize,
}

fn lookup(word: &str, names: &[&str], aliases: &[(&str, usize)]) -> Option<usize> {
    names
        .iter()
        .position(|n| n.eq_ignore_ascii_case(word))
        .or_else(|| {
            aliases
                .iter()
                .find(|(a, _)| a.eq_ignore_ascii_case(word))
                .map(|(_, i)| *i)
        })
}

/// Parse `if <input> is <set> [and <input> is <set>]… then <output> is <set>`
/// (keywords and names case-insensitive). Inputs: [`FUZZY_INPUTS`] (also
/// `AL_x/AL_y/AL_z`, `LFSF` = `LFSF_xy`); DL/AL sets [`MARGIN_SETS`], LFSF
/// sets [`SIZE_SETS`]. Outputs: [`FUZZY_OUTPUTS`] (also
/// `w_hpf_theta_roll/pitch/yaw`) with sets [`SIZE_SETS`]. The error says what
/// was wrong and what is allowed.
pub fn parse_rule(text: &str) -> Result<FuzzyRule, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let mut pos = 0;
    let expect = |kw: &str, pos: &mut usize| -> Result<(), String> {
        match words.get(*pos) {
            Some(w) if w.eq_ignore_ascii_case(kw) => {
                *pos += 1;
                Ok(())
            }
            Some(w) => Err(format!(
                "expected `{kw}` at word {} but found `{w}`; {GRAMMAR}",
                *pos + 1
            )),
            None => Err(format!(
                "expected `{kw}` at word {} but the rule ended; {GRAMMAR}",
                *pos + 1
            )),
        }
    };
    let word = |pos: usize, what: &str| -> Result<&str, String> {
        words.get(pos).copied().ok_or_else(|| {
            format!(
                "expected {what} at word {} but the rule ended; {GRAMMAR}",
                pos + 1
            )
        })
    };
    expect("if", &mut pos)?;
    let mut conditions: Vec<(usize, usize)> = Vec::new();
    loop {
        let name = word(pos, "an input variable")?;
        let input = lookup(name, &FUZZY_INPUTS, &INPUT_ALIASES).ok_or_else(|| {
            format!(
                "unknown input `{name}`; inputs are {}",
                FUZZY_INPUTS.join(", ")
            )
        })?;
        pos += 1;
        expect("is", &mut pos)?;
        let sets: &[&str; 5] = if input < FIRST_LFSF_INPUT {
            &MARGIN_SETS
        } else {
            &SIZE_SETS
        };
        let s = word(pos, "a set name")?;
        let set = lookup(s, sets, &[]).ok_or_else(|| {
            format!(
                "unknown set `{s}` for input {}; its sets are {}",
                FUZZY_INPUTS[input],
                sets.join(", ")
            )
        })?;
        pos += 1;
        if conditions.iter().any(|(i, _)| *i == input) {
            return Err(format!(
                "input {} appears twice in one rule",
                FUZZY_INPUTS[input]
            ));
        }
        conditions.push((input, set));
        match words.get(pos) {
            Some(w) if w.eq_ignore_ascii_case("and") => pos += 1,
            _ => break,
        }
    }
    if conditions.len() > MAX_CONDITIONS {
        return Err(format!(
            "{} conditions; at most {MAX_CONDITIONS} are allowed",
            conditions.len()
        ));
    }
    expect("then", &mut pos)?;
    let name = word(pos, "an output variable")?;
    let output = lookup(name, &FUZZY_OUTPUTS, &OUTPUT_ALIASES).ok_or_else(|| {
        format!(
            "unknown output `{name}`; outputs are {}",
            FUZZY_OUTPUTS.join(", ")
        )
    })?;
    pos += 1;
    expect("is", &mut pos)?;
    let s = word(pos, "a set name")?;
    let output_set = lookup(s, &SIZE_SETS, &[]).ok_or_else(|| {
        format!(
            "unknown set `{s}` for output {}; its sets are {}",
            FUZZY_OUTPUTS[output],
            SIZE_SETS.join(", ")
        )
    })?;
    pos += 1;
    if let Some(extra) = words.get(pos) {
        return Err(format!(
            "unexpected `{extra}` after the end of the rule; {GRAMMAR}"
        ));
    }
    Ok(FuzzyRule {
        conditions,
        output,
        output_set,
    })
}

const GRAMMAR: &str =
    "rules read `if <input> is <set> [and <input> is <set>]... then <output> is <set>`";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn default_is_valid_and_has_table_1() {
        let cfg = WashoutConfig::default();
        cfg.validate().expect("default washout config is valid");
        let rules = cfg.fuzzy.parsed_rules().expect("default rules parse");
        assert_eq!(rules.len(), 15 + 10 + 15 + 5 + 15);
        // DL_x is VN → w_hpf_d_x is VB.
        assert!(rules.contains(&FuzzyRule {
            conditions: vec![(0, 4)],
            output: 0,
            output_set: 4
        }));
        // LFSF_x is VS → k_x is B.
        assert!(rules.contains(&FuzzyRule {
            conditions: vec![(6, 0)],
            output: 8,
            output_set: 3
        }));
    }

    #[test]
    fn parses_multi_condition_rule_case_insensitively() {
        let r = parse_rule("IF dl_x is N AND LFSF_x IS vb then W_HPF_D_X is VB").expect("parses");
        assert_eq!(r.conditions, vec![(0, 3), (6, 4)]);
        assert_eq!((r.output, r.output_set), (0, 4));
        let r = parse_rule("if AL_y is VN then w_hpf_theta_pitch is B").expect("aliases");
        assert_eq!(r.conditions, vec![(4, 4)]);
        assert_eq!((r.output, r.output_set), (6, 3));
    }

    #[test]
    fn bad_rules_say_what_is_wrong() {
        let cases = [
            ("DL_x is VN then w_hpf_d_x is VB", "expected `if`"),
            ("if DL_q is VN then w_hpf_d_x is VB", "unknown input `DL_q`"),
            ("if DL_x is VB then w_hpf_d_x is VB", "its sets are VF, F, M, N, VN"),
            ("if LFSF_x is VN then k_x is S", "its sets are VS, S, M, B, VB"),
            ("if DL_x is VN then w_hpf_d_q is VB", "unknown output `w_hpf_d_q`"),
            ("if DL_x is VN then w_hpf_d_x is VN", "unknown set `VN` for output w_hpf_d_x"),
            ("if DL_x is VN w_hpf_d_x is VB", "expected `then`"),
            ("if DL_x is VN then w_hpf_d_x is VB please", "unexpected `please`"),
            ("if DL_x is VN then w_hpf_d_x is", "the rule ended"),
            ("if DL_x is VN and DL_x is N then w_hpf_d_x is VB", "appears twice"),
            (
                "if DL_x is VN and DL_y is N and DL_z is N and AL_roll is N and AL_yaw is N then k_x is S",
                "at most 4",
            ),
        ];
        for (text, want) in cases {
            let err = parse_rule(text).expect_err(text);
            assert!(err.contains(want), "{text}: {err}");
        }
    }

    #[test]
    fn bad_rule_in_config_names_index_and_text() {
        let err = Config::from_toml_str(
            "[washout.fuzzy]\nrules = [\"if DL_x is VN then w_hpf_d_x is VB\", \"if DL_x is huge then k_x is S\"]\n",
        )
        .expect_err("bad rule rejected");
        let msg = err.to_string();
        assert!(msg.contains("washout.fuzzy.rules[1]"), "{msg}");
        assert!(msg.contains("if DL_x is huge then k_x is S"), "{msg}");
        assert!(msg.contains("unknown set `huge`"), "{msg}");
    }

    #[test]
    fn validation_names_the_key() {
        let cases = [
            (
                "[washout.translational]\norder = 4\n",
                "washout.translational.order",
            ),
            (
                "[washout.translational]\nzeta = [1.0, 0.0, 1.0]\n",
                "washout.translational.zeta[1]",
            ),
            (
                "[washout.translational]\nomega_rad_s = [2.5, 4.0, -1.0]\n",
                "washout.translational.omega_rad_s[2]",
            ),
            (
                "[washout.tilt]\nzeta = [1.0, -1.0]\n",
                "washout.tilt.zeta[1]",
            ),
            (
                "[washout.tilt]\nrate_limit_deg_s = 0.0\n",
                "washout.tilt.rate_limit_deg_s",
            ),
            (
                "[washout.rotational]\nomega_rad_s = [1.0, 0.0, 1.0]\n",
                "washout.rotational.omega_rad_s[1]",
            ),
            (
                "[washout.fuzzy.outputs.w_hpf_d_rad_s]\nmin = [1.0, 9.0, 1.6]\n",
                "washout.fuzzy.outputs.w_hpf_d_rad_s.max[1]",
            ),
            (
                "[washout.fuzzy.outputs.tilt_rate_limit_deg_s]\nmin = 9.0\n",
                "washout.fuzzy.outputs.tilt_rate_limit_deg_s.max",
            ),
            (
                "[washout.fuzzy]\ndl_centres = [1.0, 0.8, 0.8, 0.35, 0.1]\n",
                "washout.fuzzy.dl_centres[2]",
            ),
            (
                "[washout.fuzzy.outputs.k]\nset_fractions = [0.0, 0.5, 0.4, 0.75, 1.0]\n",
                "washout.fuzzy.outputs.k.set_fractions[2]",
            ),
            (
                "[washout.fuzzy]\nlfsf_centres_mps2 = [0.0, 2.0, 1.0, 3.0, 4.0]\n",
                "washout.fuzzy.lfsf_centres_mps2[2]",
            ),
        ];
        for (toml, key) in cases {
            let err = Config::from_toml_str(toml).expect_err(toml);
            assert!(err.to_string().contains(key), "{toml}: {err}");
        }
        let err = Config::from_toml_str("[washout]\nmode = \"adaptive\"\n").expect_err("bad mode");
        assert!(err.to_string().contains("washout.mode"), "{err}");
    }

    #[test]
    fn mode_parses_from_set() {
        let cfg = Config::load(None, &["washout.mode=fixed".into()]).expect("set mode");
        assert_eq!(cfg.washout.mode, WashoutMode::Fixed);
    }
}
