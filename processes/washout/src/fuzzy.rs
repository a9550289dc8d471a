//! Fuzzy tuner (§5 of the paper): triangular input sets, min-AND rules in a
//! fixed-size table, simplified centre-of-gravity defuzzification.
//!
//! Inputs (index order of [`FUZZY_INPUTS`]): the normalised margins DL_x,
//! DL_y, DL_z, AL_roll, AL_pitch, AL_yaw (1 = far from the limit, 0 = at
//! it; sets VF, F, M, N, VN) and the low-frequency specific-force
//! magnitudes LFSF_x, LFSF_y, LFSF_z, LFSF_xy = √(LFSF_x² + LFSF_y²) in m/s²
//! (sets VS, S, M, B, VB).
//!
//! Each input's five sets are triangles peaking at the configured centres
//! and reaching zero at the neighbouring centres, with shoulders beyond the
//! end centres, so the memberships of an input always sum to 1.
//!
//! Each output has five singleton sets VS … VB at
//! `min + fraction·(max − min)`. A rule fires with the minimum of its
//! conditions' memberships; the output is `Σ wᵣ·cᵣ / Σ wᵣ` over the rules
//! naming it (the simplified centre of gravity). An output no rule fires
//! keeps its fixed-mode value (clamped to its range).

use hexacue_common::config::washout::{
    FuzzyConfig, FIRST_LFSF_INPUT, FUZZY_INPUTS, FUZZY_OUTPUTS, MAX_CONDITIONS, MAX_RULES,
};
use hexacue_common::config::ConfigError;

/// Number of fuzzy inputs.
pub(crate) const N_INPUTS: usize = FUZZY_INPUTS.len();
/// Number of fuzzy outputs.
pub(crate) const N_OUTPUTS: usize = FUZZY_OUTPUTS.len();

/// Output indices (see [`FUZZY_OUTPUTS`]).
pub(crate) mod out {
    /// ω_HPFD x, y, z.
    pub const W_HPF_D: usize = 0;
    /// ω_LPFD x, y.
    pub const W_LPF_D: usize = 3;
    /// ω_HPFθ roll, pitch, yaw.
    pub const W_HPF_THETA: usize = 5;
    /// K x, y, z.
    pub const K: usize = 8;
    /// Tilt-rate limit (rad/s in the engine).
    pub const TILT_RATE: usize = 11;
}

/// Input indices (see [`FUZZY_INPUTS`]).
pub(crate) mod input {
    /// DL x, y, z.
    pub const DL: usize = 0;
    /// AL roll, pitch, yaw.
    pub const AL: usize = 3;
    /// LFSF x, y, z.
    pub const LFSF: usize = 6;
    /// LFSF_xy.
    pub const LFSF_XY: usize = 9;
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Rule {
    /// Flat membership index `input·5 + set` of the first condition (every
    /// rule has one).
    first: u8,
    /// Flat indices of the further `and`-joined conditions.
    rest: [u8; MAX_CONDITIONS - 1],
    n_rest: u8,
    output: u8,
    /// The output set's singleton centre.
    centre: f64,
}

/// Compiled fuzzy system; [`FuzzyEngine::evaluate`] does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FuzzyEngine {
    /// Input set centres in ascending order.
    centres: [[f64; 5]; N_INPUTS],
    /// Set index (0..5 as in the config) of each ascending position.
    set_at: [[u8; 5]; N_INPUTS],
    /// The rules grouped by output (stable: in file order within a group).
    rules: [Rule; MAX_RULES],
    /// End of each output's group in `rules` (its start is the previous
    /// group's end).
    group_end: [usize; N_OUTPUTS],
    /// Output when no rule fires.
    fallback: [f64; N_OUTPUTS],
}

/// `[min, max]` of every output, in engine units (tilt rate in rad/s).
pub(crate) fn output_ranges(cfg: &FuzzyConfig) -> [(f64, f64); N_OUTPUTS] {
    output_sets(cfg).map(|(lo, hi, _)| (lo, hi))
}

/// `(min, max, set fractions)` of every output, in engine units.
fn output_sets(cfg: &FuzzyConfig) -> [(f64, f64, [f64; 5]); N_OUTPUTS] {
    let o = &cfg.outputs;
    let mut r = [(0.0, 0.0, [0.0; 5]); N_OUTPUTS];
    for i in 0..3 {
        let (a, b, c) = (&o.w_hpf_d_rad_s, &o.w_hpf_theta_rad_s, &o.k);
        r[out::W_HPF_D + i] = (a.min[i], a.max[i], a.set_fractions);
        r[out::W_HPF_THETA + i] = (b.min[i], b.max[i], b.set_fractions);
        r[out::K + i] = (c.min[i], c.max[i], c.set_fractions);
    }
    for i in 0..2 {
        let a = &o.w_lpf_d_rad_s;
        r[out::W_LPF_D + i] = (a.min[i], a.max[i], a.set_fractions);
    }
    let t = &o.tilt_rate_limit_deg_s;
    r[out::TILT_RATE] = (t.min.to_radians(), t.max.to_radians(), t.set_fractions);
    r
}

/// Output set centres `[output][set]`.
pub(crate) fn output_centres(cfg: &FuzzyConfig) -> [[f64; 5]; N_OUTPUTS] {
    output_sets(cfg).map(|(lo, hi, f)| f.map(|f| lo + f * (hi - lo)))
}

impl FuzzyEngine {
    /// Compile `cfg` (validated here too). `fixed` holds the fixed-mode
    /// value of every output, used (clamped to the range) when no rule
    /// names an output or none fires.
    pub fn new(cfg: &FuzzyConfig, fixed: &[f64; N_OUTPUTS]) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let parsed = cfg.parsed_rules()?;
        let mut centres = [[0.0; 5]; N_INPUTS];
        let mut set_at = [[0u8; 5]; N_INPUTS];
        for i in 0..N_INPUTS {
            let c = if i < FIRST_LFSF_INPUT {
                if i < input::AL {
                    &cfg.dl_centres
                } else {
                    &cfg.al_centres
                }
            } else {
                &cfg.lfsf_centres_mps2
            };
            // Margin centres are decreasing (VF first), LFSF increasing.
            let decreasing = c[0] > c[4];
            for j in 0..5 {
                let set = if decreasing { 4 - j } else { j };
                centres[i][j] = c[set];
                set_at[i][j] = set as u8;
            }
        }
        let out_centres = output_centres(cfg);
        let mut rules = [Rule::default(); MAX_RULES];
        for (slot, r) in rules.iter_mut().zip(&parsed) {
            let flat = |&(inp, set): &(usize, usize)| (inp * 5 + set) as u8;
            // The parser gives every rule at least one condition.
            slot.first = r.conditions.first().map_or(0, flat);
            for (k, c) in r.conditions.iter().skip(1).enumerate() {
                slot.rest[k] = flat(c);
            }
            slot.n_rest = r.conditions.len().saturating_sub(1) as u8;
            slot.output = r.output as u8;
            slot.centre = out_centres[r.output][r.output_set];
        }
        // Group by output, keeping the file order within each group: every
        // output's sums then add the same terms in the same order as
        // before, in registers instead of through memory.
        rules[..parsed.len()].sort_by_key(|r| r.output);
        let mut group_end = [0; N_OUTPUTS];
        for (o, end) in group_end.iter_mut().enumerate() {
            *end = rules[..parsed.len()]
                .iter()
                .filter(|r| usize::from(r.output) <= o)
                .count();
        }
        let ranges = output_ranges(cfg);
        let mut fallback = [0.0; N_OUTPUTS];
        for o in 0..N_OUTPUTS {
            fallback[o] = fixed[o].clamp(ranges[o].0, ranges[o].1);
        }
        Ok(FuzzyEngine {
            centres,
            set_at,
            rules,
            group_end,
            fallback,
        })
    }

    /// Memberships of every input in its five sets, indexed `[input][set]`.
    pub fn memberships(&self, inputs: &[f64; N_INPUTS]) -> [[f64; 5]; N_INPUTS] {
        let mut mu = [[0.0; 5]; N_INPUTS];
        for i in 0..N_INPUTS {
            let c = &self.centres[i];
            let x = inputs[i];
            let m = &mut mu[i];
            let at = &self.set_at[i];
            // NaN goes to the lowest set (margin: VN, the safe side).
            if x.is_nan() || x <= c[0] {
                m[at[0] as usize] = 1.0;
            } else if x >= c[4] {
                m[at[4] as usize] = 1.0;
            } else {
                let mut j = 0;
                while x >= c[j + 1] {
                    j += 1;
                }
                let hi = (x - c[j]) / (c[j + 1] - c[j]);
                m[at[j] as usize] = 1.0 - hi;
                m[at[j + 1] as usize] = hi;
            }
        }
        mu
    }

    /// Every output from the inputs.
    pub fn evaluate(&self, inputs: &[f64; N_INPUTS]) -> [f64; N_OUTPUTS] {
        let mu = self.memberships(inputs);
        let mu = mu.as_flattened();
        let mut y = self.fallback;
        let mut start = 0;
        for o in 0..N_OUTPUTS {
            let end = self.group_end[o];
            let (mut num, mut den) = (0.0, 0.0);
            for r in &self.rules[start..end] {
                // min-AND (`1.min(μ) = μ`: memberships lie in [0, 1]).
                let mut w: f64 = mu[usize::from(r.first)];
                for &c in &r.rest[..usize::from(r.n_rest)] {
                    w = w.min(mu[usize::from(c)]);
                }
                // No `w == 0` shortcut: a branch-free accumulation is faster
                // than a data-dependent skip over the idle rules.
                num += w * r.centre;
                den += w;
            }
            start = end;
            if den > 1e-12 {
                y[o] = num / den;
            }
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexacue_common::config::washout::{WashoutConfig, MARGIN_SETS, SIZE_SETS};
    use proptest::prelude::*;

    fn engine(cfg: &FuzzyConfig) -> FuzzyEngine {
        FuzzyEngine::new(cfg, &[0.0; N_OUTPUTS]).expect("default compiles")
    }

    /// Mid-range inputs: margins M, LFSF M.
    fn neutral_inputs(cfg: &FuzzyConfig) -> [f64; N_INPUTS] {
        let mut x = [0.0; N_INPUTS];
        for i in 0..N_INPUTS {
            x[i] = if i < input::AL {
                cfg.dl_centres[2]
            } else if i < input::LFSF {
                cfg.al_centres[2]
            } else {
                cfg.lfsf_centres_mps2[2]
            };
        }
        x
    }

    #[test]
    fn memberships_form_a_partition_and_peak_at_centres() {
        let cfg = WashoutConfig::default().fuzzy;
        let e = engine(&cfg);
        for (set, &c) in cfg.dl_centres.iter().enumerate() {
            let mut x = [0.0; N_INPUTS];
            x[0] = c;
            let mu = e.memberships(&x);
            assert_eq!(mu[0][set], 1.0, "DL_x = {c} is fully {}", MARGIN_SETS[set]);
        }
        for k in 0..=100 {
            let mut x = [0.0; N_INPUTS];
            x[0] = k as f64 / 100.0;
            x[6] = k as f64 * 0.05;
            let mu = e.memberships(&x);
            assert!((mu[0].iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!((mu[6].iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    /// Sweep input `inp` from its VF/VS end to its VN/VB end with the others
    /// at M; return the output `o` along the sweep.
    fn sweep(e: &FuzzyEngine, cfg: &FuzzyConfig, inp: usize, o: usize) -> Vec<f64> {
        let ends = if inp < input::AL {
            (cfg.dl_centres[0], cfg.dl_centres[4])
        } else if inp < input::LFSF {
            (cfg.al_centres[0], cfg.al_centres[4])
        } else {
            (cfg.lfsf_centres_mps2[0], cfg.lfsf_centres_mps2[4])
        };
        let mut x = neutral_inputs(cfg);
        (0..=200)
            .map(|k| {
                x[inp] = ends.0 + (ends.1 - ends.0) * k as f64 / 200.0;
                e.evaluate(&x)[o]
            })
            .collect()
    }

    /// Monotonic with a real change: +1 rising, −1 falling.
    fn assert_monotonic(name: &str, ys: &[f64], direction: f64) {
        for w in ys.windows(2) {
            assert!(
                (w[1] - w[0]) * direction >= -1e-12,
                "{name}: {} then {}",
                w[0],
                w[1]
            );
        }
        let span = (ys[ys.len() - 1] - ys[0]) * direction;
        assert!(
            span > 0.0,
            "{name}: no change ({} → {})",
            ys[0],
            ys[ys.len() - 1]
        );
    }

    #[test]
    fn each_row_of_table_1_moves_its_output_in_the_stated_direction() {
        let cfg = WashoutConfig::default().fuzzy;
        let e = engine(&cfg);
        let centres = output_centres(&cfg);
        // (input, output, output set at the VF/VS end, at the VN/VB end);
        // sets VS = 0 … VB = 4.
        let mut rows = Vec::new();
        for a in 0..3 {
            // DL → ω_HPFD: VF→VS … VN→VB.
            rows.push((input::DL + a, out::W_HPF_D + a, 0, 4));
            // AL → ω_HPFθ: VF→VS … VN→VB.
            rows.push((input::AL + a, out::W_HPF_THETA + a, 0, 4));
            // LFSF → K: VS→B … VB→S.
            rows.push((input::LFSF + a, out::K + a, 3, 1));
        }
        // AL → ω_LPFD: VF→VB … VN→VS (pitch margin → x, roll margin → y).
        rows.push((input::AL + 1, out::W_LPF_D, 4, 0));
        rows.push((input::AL, out::W_LPF_D + 1, 4, 0));
        // LFSF → tilt-rate limit: VS→VS … VB→VB.
        rows.push((input::LFSF_XY, out::TILT_RATE, 0, 4));
        for (inp, o, first, last) in rows {
            let ys = sweep(&e, &cfg, inp, o);
            let name = format!("{} → {}", FUZZY_INPUTS[inp], FUZZY_OUTPUTS[o]);
            let dir = if last > first { 1.0 } else { -1.0 };
            assert_monotonic(&name, &ys, dir);
            // With single-input rules the ends hit the table's sets exactly.
            let centre = |set: usize| centres[o][set];
            assert!(
                (ys[0] - centre(first)).abs() < 1e-9 && (ys[200] - centre(last)).abs() < 1e-9,
                "{name}: {} … {}, want {} … {} ({} … {})",
                ys[0],
                ys[200],
                centre(first),
                centre(last),
                SIZE_SETS[first],
                SIZE_SETS[last]
            );
        }
    }

    #[test]
    fn an_input_moves_only_the_outputs_its_rules_name() {
        let cfg = WashoutConfig::default().fuzzy;
        let e = engine(&cfg);
        let ys = sweep(&e, &cfg, input::DL, out::W_HPF_D + 1);
        assert!(
            ys.iter().all(|y| (y - ys[0]).abs() < 1e-12),
            "DL_x leaves w_hpf_d_y alone"
        );
    }

    #[test]
    fn multi_condition_rule_uses_min_and_unnamed_outputs_fall_back() {
        // An explicit setup, so the hand computation below stays valid.
        let mut cfg = WashoutConfig::default().fuzzy;
        cfg.dl_centres = [1.0, 0.8, 0.6, 0.35, 0.1];
        cfg.lfsf_centres_mps2 = [0.0, 0.5, 1.0, 2.0, 3.0];
        cfg.outputs.w_hpf_d_rad_s.min = [1.0, 1.0, 1.0];
        cfg.outputs.w_hpf_d_rad_s.max = [6.0, 6.0, 6.0];
        cfg.outputs.w_hpf_d_rad_s.set_fractions = [0.0, 0.25, 0.5, 0.75, 1.0];
        cfg.rules = vec![
            "if DL_x is N and LFSF_x is VB then w_hpf_d_x is VB".into(),
            "if DL_x is VF then w_hpf_d_x is VS".into(),
        ];
        let mut fixed = [0.0; N_OUTPUTS];
        fixed[out::W_HPF_D + 1] = 3.3;
        fixed[out::W_HPF_D + 2] = 100.0;
        let e = FuzzyEngine::new(&cfg, &fixed).expect("compiles");
        let mut x = [0.0; N_INPUTS];
        // DL_x = 0.45, between N (0.35) and M (0.6): N = 0.6.
        // LFSF_x = 2.3, between B (2) and VB (3): VB = 0.3.
        x[input::DL] = 0.35 + 0.4 * 0.25;
        x[input::LFSF] = 2.0 + 0.3;
        let y = e.evaluate(&x);
        // Only rule 0 fires, strength min(0.6, 0.3) = 0.3 → VB = 6.
        assert!((y[out::W_HPF_D] - 6.0).abs() < 1e-12, "{}", y[out::W_HPF_D]);
        // DL_x = 0.9: VF 0.5, F 0.5, N 0 → rule 1 alone (0.5) → VS = 1.
        x[input::DL] = 0.9;
        let y = e.evaluate(&x);
        assert!((y[out::W_HPF_D] - 1.0).abs() < 1e-12, "{}", y[out::W_HPF_D]);
        // DL_x = 0.1 (VN): neither rule fires → the fixed value, clamped.
        fixed[out::W_HPF_D] = 2.5;
        let e = FuzzyEngine::new(&cfg, &fixed).expect("compiles");
        x[input::DL] = 0.1;
        assert_eq!(e.evaluate(&x)[out::W_HPF_D], 2.5);
        // No rule names w_hpf_d_y / _z: fixed value, clamped to the range.
        assert_eq!(y[out::W_HPF_D + 1], 3.3);
        assert_eq!(y[out::W_HPF_D + 2], 6.0);
    }

    proptest! {
        #[test]
        fn outputs_stay_within_their_ranges(
            margins in proptest::array::uniform6(-0.5f64..1.5),
            lfsf in proptest::array::uniform4(0.0f64..20.0),
            fractions in proptest::array::uniform5(0.0f64..1.0),
        ) {
            let mut cfg = WashoutConfig::default().fuzzy;
            let mut f = fractions;
            f.sort_by(|a, b| a.total_cmp(b));
            if f.windows(2).all(|w| w[1] > w[0]) {
                cfg.outputs.w_hpf_d_rad_s.set_fractions = f;
                cfg.outputs.k.set_fractions = f;
            }
            let e = engine(&cfg);
            let mut x = [0.0; N_INPUTS];
            x[..6].copy_from_slice(&margins);
            x[6..].copy_from_slice(&lfsf);
            let y = e.evaluate(&x);
            for (o, (lo, hi)) in output_ranges(&cfg).iter().enumerate() {
                prop_assert!(y[o] >= *lo - 1e-12 && y[o] <= *hi + 1e-12, "{} = {} outside [{lo}, {hi}]", FUZZY_OUTPUTS[o], y[o]);
            }
        }
    }
}
