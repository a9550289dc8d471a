//! Cue-quality scores: what the rider perceives on the platform against
//! what the rider would perceive in the vehicle, both through the
//! [`vestibular`](crate::vestibular) models, per channel (specific force
//! x, y, z through the otoliths; angular rate roll, pitch, yaw through the
//! canals):
//!
//! - **RMS** and **peak** of the perceived error (platform − vehicle);
//! - **correlation**: normalized (Pearson) correlation of the two perceived
//!   signals (none when either is flat);
//! - **delay**: the lag of the cross-correlation peak within ±2 s, positive
//!   when the platform's cue comes later;
//! - **false cues**: episodes in which the perceived platform signal is of
//!   the opposite sign to the vehicle's and above the model's response to
//!   the perception threshold (otoliths: K·0.17 m/s² on x, y, K·0.28 m/s²
//!   on z; canals: 2 deg/s roll/pitch, 1.6 deg/s yaw), and their total time;
//! - **workspace usage**: peak and RMS over frames of the largest leg
//!   excursion over the room on its side (1 = at a limit);
//! - **fitness** = 1 / Σ RMS over the six channels (m/s² and rad/s), the
//!   score of ZiGaMi's StewardPlatformEvaluation (there: a 50 Hz platform
//!   against a 500 Hz ideal; here both at 50 Hz).
//!
//! Specific forces enter with gravity removed from z, so a signal and its
//! sign are the deviation from rest; the models are linear, so the errors
//! do not depend on it.

use crate::vestibular::{Canal, LagSum, Otolith, THRESHOLDS};

/// Channel names, in order.
pub const CHANNELS: [&str; 6] = ["f_x", "f_y", "f_z", "w_roll", "w_pitch", "w_yaw"];

/// Rides at least this long (frames) are scored on two threads.
pub const PARALLEL_FRAMES: usize = 20_000;

/// Largest delay searched, s.
pub const MAX_DELAY_S: f64 = 2.0;

/// Six signals: specific force x, y, z (gravity removed), m/s²; angular
/// rate roll, pitch, yaw, rad/s.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Motion(pub [Vec<f64>; 6]);

/// The models of the six channels.
#[derive(Debug, Clone)]
pub struct Vestibular {
    models: [LagSum; 6],
    thresholds: [f64; 6],
}

impl Default for Vestibular {
    fn default() -> Self {
        let oto = Otolith::default();
        let [r, p, y] = Canal::axes();
        let o = oto.model();
        let mut thresholds = THRESHOLDS;
        for t in thresholds.iter_mut().take(3) {
            *t *= oto.k;
        }
        Vestibular {
            models: [o.clone(), o.clone(), o, r.model(), p.model(), y.model()],
            thresholds,
        }
    }
}

impl Vestibular {
    /// The perceived signals.
    pub fn perceive(&self, m: &Motion, dt_s: f64) -> Motion {
        Motion(std::array::from_fn(|i| {
            self.models[i].simulate(&m.0[i], dt_s)
        }))
    }

    /// Threshold on the perceived signal of each channel.
    pub fn thresholds(&self) -> [f64; 6] {
        self.thresholds
    }
}

/// Scores of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ChannelScore {
    /// RMS of the perceived error.
    pub rms_error: f64,
    /// Largest |perceived error|.
    pub peak_error: f64,
    /// Pearson correlation of perceived vehicle and platform signals.
    pub correlation: Option<f64>,
    /// Cross-correlation lag, s (positive: the platform is late).
    pub delay_s: Option<f64>,
    /// Opposite-sign episodes above the threshold.
    pub false_cues: usize,
    /// Their total duration, s.
    pub false_cue_s: f64,
}

/// Every score of a ride.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct CueScores {
    /// Per channel, in [`CHANNELS`] order.
    pub channels: [ChannelScore; 6],
    /// Σ RMS of the six perceived errors.
    pub sum_rms: f64,
    /// 1 / `sum_rms`.
    pub fitness: f64,
    /// Largest leg excursion over its room (1 = at a limit).
    pub workspace_peak: f64,
    /// RMS over frames of the per-frame largest excursion.
    pub workspace_rms: f64,
}

impl CueScores {
    /// All false-cue episodes.
    pub fn false_cues(&self) -> usize {
        self.channels.iter().map(|c| c.false_cues).sum()
    }
}

/// Scores of `platform` against `vehicle` (same length, sampled every
/// `dt_s`), with `workspace` the per-frame usage (see [`leg_usage`]).
pub fn score(
    vestibular: &Vestibular,
    vehicle: &Motion,
    platform: &Motion,
    workspace: &[f64],
    dt_s: f64,
) -> CueScores {
    let th = vestibular.thresholds();
    let one = |i: usize| {
        let m = &vestibular.models[i];
        let (v, p) = (
            m.simulate(&vehicle.0[i], dt_s),
            m.simulate(&platform.0[i], dt_s),
        );
        channel(&v, &p, th[i], dt_s)
    };
    // Each channel is independent: a long ride's six are scored on two
    // threads (the same arithmetic, so the same scores to the bit).
    let channels: [ChannelScore; 6] = if vehicle.0[0].len() >= PARALLEL_FRAMES {
        std::thread::scope(|s| {
            let other = s.spawn(|| [one(3), one(4), one(5)]);
            let [a, b, c] = [one(0), one(1), one(2)];
            let [d, e, f] = other.join().expect("a scoring thread panicked");
            [a, b, c, d, e, f]
        })
    } else {
        std::array::from_fn(one)
    };
    let sum_rms: f64 = channels.iter().map(|c: &ChannelScore| c.rms_error).sum();
    CueScores {
        channels,
        sum_rms,
        fitness: if sum_rms > 0.0 {
            1.0 / sum_rms
        } else {
            f64::INFINITY
        },
        workspace_peak: workspace.iter().copied().fold(0.0, f64::max),
        workspace_rms: rms(workspace),
    }
}

fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Scores of one channel from its perceived signals.
pub fn channel(v: &[f64], p: &[f64], threshold: f64, dt_s: f64) -> ChannelScore {
    let n = v.len().min(p.len());
    let (v, p) = (&v[..n], &p[..n]);
    let err: Vec<f64> = v.iter().zip(p).map(|(a, b)| b - a).collect();
    let correlation = pearson(v, p);
    let delay_s = correlation.map(|_| delay(v, p, (MAX_DELAY_S / dt_s) as usize) as f64 * dt_s);
    let (mut episodes, mut frames, mut inside) = (0, 0, false);
    for (a, b) in v.iter().zip(p) {
        let false_cue = a * b < 0.0 && b.abs() > threshold;
        if false_cue {
            frames += 1;
            if !inside {
                episodes += 1;
            }
        }
        inside = false_cue;
    }
    ChannelScore {
        rms_error: rms(&err),
        peak_error: err.iter().fold(0.0, |m, e| m.max(e.abs())),
        correlation,
        delay_s,
        false_cues: episodes,
        false_cue_s: frames as f64 * dt_s,
    }
}

/// Pearson correlation; `None` when either signal is flat.
pub fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    let scale = a.len().max(1) as f64;
    (saa / scale > 1e-12 && sbb / scale > 1e-12).then(|| sab / (saa * sbb).sqrt())
}

/// Lag (samples) at which `Σ a[k]·b[k+lag]` (means removed) peaks, within
/// ±`max_lag`; positive when `b` comes later than `a`. Ties go to the
/// smallest lag.
///
/// The sums of all lags are accumulated together, `k` outermost and the
/// lags innermost: each lag's sum takes the same terms in the same order
/// (`k` ascending) as summing one lag at a time, so the sums are the same
/// to the bit, but the inner loop is a run of independent sums instead of
/// one long chain of dependent additions (a 1-hour ride, ±2 s: 201 lags ×
/// 180,000 frames per channel).
pub fn delay(a: &[f64], b: &[f64], max_lag: usize) -> i64 {
    let (ma, mb) = (mean(a), mean(b));
    let n = a.len().min(b.len());
    if n == 0 {
        return 0;
    }
    let lag_max = max_lag.min(n - 1);
    let ca: Vec<f64> = a[..n].iter().map(|x| x - ma).collect();
    let cb: Vec<f64> = b[..n].iter().map(|y| y - mb).collect();
    // sums[j] belongs to lag j − lag_max.
    let mut sums = vec![0.0; 2 * lag_max + 1];
    for (k, &x) in ca.iter().enumerate() {
        // Lags with 0 ≤ k + lag < n.
        let j_lo = lag_max.saturating_sub(k);
        let j_hi = (n - 1 - k + lag_max).min(2 * lag_max);
        let b_lo = k + j_lo - lag_max;
        let width = j_hi + 1 - j_lo;
        for (s, &y) in sums[j_lo..=j_hi].iter_mut().zip(&cb[b_lo..b_lo + width]) {
            *s += x * y;
        }
    }
    let mut best = (f64::NEG_INFINITY, 0);
    for (j, &s) in sums.iter().enumerate() {
        if s > best.0 {
            best = (s, j as i64 - lag_max as i64);
        }
    }
    best.1
}

/// Per-frame workspace usage: the largest `|lᵢ − l_neutral,ᵢ|` over the room
/// on that side (`l_max − l_neutral` or `l_neutral − l_min`).
pub fn leg_usage(legs: &[[f64; 6]], neutral: &[f64; 6], min_m: f64, max_m: f64) -> Vec<f64> {
    legs.iter()
        .map(|l| {
            (0..6)
                .map(|i| {
                    let d = l[i] - neutral[i];
                    let room = if d >= 0.0 {
                        max_m - neutral[i]
                    } else {
                        neutral[i] - min_m
                    };
                    if room > 0.0 {
                        d.abs() / room
                    } else {
                        1.0
                    }
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

/// Euler rates from sampled angles (backward differences, 0 at the first
/// sample).
pub fn rates(angles: &[f64], dt_s: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(angles.len());
    for k in 0..angles.len() {
        out.push(if k == 0 {
            0.0
        } else {
            (angles[k] - angles[k - 1]) / dt_s
        });
    }
    out
}
