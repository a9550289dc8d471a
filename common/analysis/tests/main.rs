//! The analysis library against hand-computed values: step and sine
//! responses of the vestibular models from their closed forms, the scores
//! of signals whose RMS, correlation, delay and false cues are known
//! analytically.

use approx::assert_relative_eq;
use hexacue_analysis::fit::ratio_and_lead;
use hexacue_analysis::scores::{channel, leg_usage, score, Motion, Vestibular};
use hexacue_analysis::table::Table;
use hexacue_analysis::vestibular::{Canal, Otolith};
use std::f64::consts::PI;

const DT: f64 = 0.02;

/// Otolith step response, by hand from the partial fractions:
/// `K[A(1 − e^{−t/τL}) + B(1 − e^{−t/τs})]`, `A = (τL − τa)/(τL − τs)`,
/// `B = (τa − τs)/(τL − τs)`; with K 0.4, τa 13.2, τL 5.33, τs 0.66:
/// 0.72272 at 1 s, 0.66327 at 5 s, 0.41582 at 20 s, → K = 0.4.
#[test]
fn otolith_step_matches_its_closed_form() {
    let y = Otolith::default().model().simulate(&vec![1.0; 3001], DT);
    assert_eq!(y[0], 0.0);
    for (t, want) in [
        (1.0, 0.722_716_668_748),
        (5.0, 0.663_271_965_985),
        (20.0, 0.415_815_940_472),
    ] {
        let k = (t / DT) as usize;
        assert_relative_eq!(y[k], want, max_relative = 1e-9);
    }
    assert_relative_eq!(
        Otolith::default().model().dc_gain(),
        0.4,
        max_relative = 1e-12
    );
    // The partial fractions themselves: A, B.
    let terms = Otolith::default().model().terms;
    assert_relative_eq!(terms[0].0, 0.4 * -7.87 / 4.67, max_relative = 1e-12);
    assert_relative_eq!(terms[1].0, 0.4 * 12.54 / 4.67, max_relative = 1e-12);
}

/// Roll canal (τa 30, τL 6.1, τs 0.1) step in rate: residues 0.256084,
/// −1.276151, 1.020067 (sum 0: no steady response); step response
/// 0.916996 at 0.5 s, 0.679844 at 2 s, 0.064218 at 10 s.
#[test]
fn canal_step_matches_its_closed_form() {
    let m = Canal::axes()[0].model();
    let c: Vec<f64> = m.terms.iter().map(|t| t.0).collect();
    assert_relative_eq!(c[0], 0.256_083_737_983, max_relative = 1e-9);
    assert_relative_eq!(c[1], -1.276_150_627_615, max_relative = 1e-9);
    assert_relative_eq!(c[2], 1.020_066_889_632, max_relative = 1e-9);
    assert!(m.dc_gain().abs() < 1e-12);
    let y = m.simulate(&vec![1.0; 600], DT);
    for (t, want) in [
        (0.5, 0.916_996_133_138),
        (2.0, 0.679_844_162_724),
        (10.0, 0.064_218_115_949),
    ] {
        assert_relative_eq!(y[(t / DT) as usize], want, max_relative = 1e-9);
    }
}

/// Sines at 1 rad/s: otolith gain `K√(1+τa²)/(√(1+τL²)√(1+τs²))` = 0.814930,
/// phase atan τa − atan τL − atan τs = −27.131°; roll canal 0.981385, +5.508°.
#[test]
fn sine_responses_match_the_transfer_functions() {
    let f_hz = 1.0 / (2.0 * PI);
    for (m, gain, phase) in [
        (
            Otolith::default().model(),
            0.814_930_361_538,
            -27.130_979_656,
        ),
        (Canal::axes()[0].model(), 0.981_385_164_492, 5.508_499_470),
    ] {
        let (g, p) = m.gain_phase(1.0);
        assert_relative_eq!(g, gain, max_relative = 1e-9);
        assert_relative_eq!(p.to_degrees(), phase, max_relative = 1e-9);
        // Simulated: 300 s to settle, then 10 periods fitted.
        let n = (400.0 / DT) as usize;
        let u: Vec<f64> = (0..n).map(|k| (k as f64 * DT).sin()).collect();
        let y = m.simulate(&u, DT);
        let (ratio, lead) = ratio_and_lead(&y, DT, f_hz, 1.0, (300.0 / DT) as usize, 10);
        assert_relative_eq!(ratio, gain, max_relative = 2e-3);
        let lead = if lead > 180.0 { lead - 360.0 } else { lead };
        assert!((lead - phase).abs() < 0.2, "{lead} vs {phase}");
    }
}

/// Perceived signals `v = sin Ωt`, `p = ½·sin Ω(t − 0.2 s)` at 0.5 Hz over
/// 10 periods: with φ = Ω·0.2 s = 0.2π, correlation cos φ = 0.809017, delay
/// 0.2 s, RMS error |½e^{−jφ} − 1|/√2 = 0.469568, peak 0.664066; false cues
/// with threshold 0.1: two episodes a period (20), each while
/// `t mod ½ s < 0.2 − asin(0.2)/Ω = 0.135905 s` (2.72 s in all).
#[test]
fn channel_scores_of_a_delayed_half_sine() {
    let om = PI;
    let n = (20.0 / DT) as usize;
    let v: Vec<f64> = (0..n).map(|k| (om * k as f64 * DT).sin()).collect();
    let p: Vec<f64> = (0..n)
        .map(|k| 0.5 * (om * (k as f64 * DT - 0.2)).sin())
        .collect();
    let s = channel(&v, &p, 0.1, DT);
    assert_relative_eq!(s.correlation.expect("both vary"), 0.809_017, epsilon = 1e-4);
    assert_relative_eq!(s.delay_s.expect("delay"), 0.2, epsilon = 1e-9);
    assert_relative_eq!(s.rms_error, 0.469_568, epsilon = 1e-4);
    assert_relative_eq!(s.peak_error, 0.664_066, epsilon = 2e-3);
    assert_eq!(s.false_cues, 20);
    // Sampled at 20 ms, each episode is its length to within a frame.
    assert!(
        (s.false_cue_s - 20.0 * 0.135_905).abs() <= 20.0 * DT,
        "{}",
        s.false_cue_s
    );
    // A flat signal has no correlation and no delay.
    let flat = channel(&vec![0.0; n], &p, 0.1, DT);
    assert_eq!((flat.correlation, flat.delay_s), (None, None));
}

/// The whole score of a platform that reproduces the vehicle exactly, and
/// of one that misses a constant 0.5 m/s² on x: the x error is the
/// otolith's step response to 0.5, whose peak is at
/// `t* = ln(−B·τL/(A·τs)) / (1/τs − 1/τL)` = 1.9245 s, `0.5·y(t*)` = 0.40581.
#[test]
fn ride_scores_and_the_fitness() {
    let n = (120.0 / DT) as usize;
    let vehicle = Motion(std::array::from_fn(|i| {
        (0..n)
            .map(|k| {
                if i == 0 {
                    0.5
                } else {
                    0.1 * (0.3 * k as f64 * DT + i as f64).sin()
                }
            })
            .collect()
    }));
    let same = score(&Vestibular::default(), &vehicle, &vehicle, &[0.2, 0.5], DT);
    assert_eq!(same.sum_rms, 0.0);
    assert!(same.fitness.is_infinite());
    assert_eq!(same.workspace_peak, 0.5);
    assert_relative_eq!(same.workspace_rms, (0.29f64 / 2.0).sqrt(), epsilon = 1e-12);
    for c in &same.channels[1..] {
        assert_relative_eq!(c.correlation.expect("varies"), 1.0, epsilon = 1e-12);
        assert_eq!(c.delay_s, Some(0.0));
    }
    let mut missing = vehicle.clone();
    missing.0[0] = vec![0.0; n];
    let s = score(&Vestibular::default(), &vehicle, &missing, &[], DT);
    let last = s.channels[0];
    assert_relative_eq!(last.peak_error, 0.405_81, epsilon = 2e-4);
    assert!(s.channels[1..].iter().all(|c| c.rms_error == 0.0));
    assert_relative_eq!(
        s.fitness,
        1.0 / s.channels[0].rms_error,
        max_relative = 1e-12
    );
}

#[test]
fn leg_usage_is_the_largest_excursion_over_its_room() {
    let neutral = [0.5; 6];
    let legs = [
        [0.5, 0.55, 0.5, 0.5, 0.5, 0.45],
        [0.6, 0.5, 0.5, 0.5, 0.5, 0.5],
    ];
    // Room: 0.2 above (0.7), 0.1 below (0.4).
    let u = leg_usage(&legs, &neutral, 0.4, 0.7);
    assert_relative_eq!(u[0], 0.5, epsilon = 1e-12);
    assert_relative_eq!(u[1], 0.5, epsilon = 1e-12);
}

#[test]
fn tables_read_the_sim_csv_and_write_it_back() {
    let t = Table::parse_csv("\u{feff}t_s,x_m\n0,1.5\n0.02,NaN\n").expect("csv");
    assert_eq!(t.len(), 2);
    assert_eq!(t.col("x_m").expect("x")[0], 1.5);
    assert!(t.col("x_m").expect("x")[1].is_nan());
    assert_eq!(Table::parse_csv(&t.to_csv()).expect("again").names, t.names);
    let e = Table::parse_csv("a,b\n1\n").expect_err("short row");
    assert!(e.to_string().contains("line 2"), "{e}");
}

/// The cross-correlation peak as summed one lag at a time (the definition).
fn delay_one_lag_at_a_time(a: &[f64], b: &[f64], max_lag: usize) -> i64 {
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
    let (ma, mb) = (mean(a), mean(b));
    let n = a.len().min(b.len()) as i64;
    let max_lag = (max_lag as i64).min(n - 1);
    let mut best = (f64::NEG_INFINITY, 0);
    for lag in -max_lag..=max_lag {
        let mut s = 0.0;
        for k in 0.max(-lag)..n.min(n - lag) {
            s += (a[k as usize] - ma) * (b[(k + lag) as usize] - mb);
        }
        if s > best.0 {
            best = (s, lag);
        }
    }
    best.1
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

    /// All lags summed together find the same peak as one lag at a time,
    /// ties included (small integers give exact ties), for any lengths and
    /// search widths.
    #[test]
    fn delay_is_the_peak_of_the_cross_correlation(
        a in proptest::collection::vec(-2i8..=2, 0..200),
        b in proptest::collection::vec(-2i8..=2, 0..200),
        smooth in proptest::collection::vec(-1e3f64..1e3, 0..400),
        max_lag in 0usize..300,
    ) {
        // Each signal followed by its negative: the means are exactly 0, the
        // sums exact integers, and equal peaks at several lags common.
        let mirrored = |v: Vec<i8>| -> Vec<f64> {
            let v: Vec<f64> = v.into_iter().map(f64::from).collect();
            v.iter().copied().chain(v.iter().map(|x| -x)).collect()
        };
        let (a, b) = (mirrored(a), mirrored(b));
        proptest::prop_assert_eq!(
            hexacue_analysis::scores::delay(&a, &b, max_lag),
            delay_one_lag_at_a_time(&a, &b, max_lag)
        );
        let shifted: Vec<f64> = smooth.iter().skip(7).copied().collect();
        proptest::prop_assert_eq!(
            hexacue_analysis::scores::delay(&smooth, &shifted, max_lag),
            delay_one_lag_at_a_time(&smooth, &shifted, max_lag)
        );
    }
}

/// A long ride's six channels are scored on two threads: the scores are
/// those of each channel scored on its own, to the bit.
#[test]
fn a_long_ride_scored_on_two_threads_equals_each_channel_on_its_own() {
    use hexacue_analysis::scores::PARALLEL_FRAMES;
    let n = PARALLEL_FRAMES + 123;
    let sig = |a: f64, f: f64, ph: f64| -> Vec<f64> {
        (0..n)
            .map(|k| a * (2.0 * PI * f * k as f64 * DT + ph).sin())
            .collect()
    };
    let vehicle = Motion(std::array::from_fn(|i| {
        sig(1.0 + i as f64, 0.1 * (i + 1) as f64, 0.0)
    }));
    let platform = Motion(std::array::from_fn(|i| {
        sig(0.5 + i as f64, 0.1 * (i + 1) as f64, 0.3)
    }));
    let v = Vestibular::default();
    let s = score(&v, &vehicle, &platform, &vec![0.5; n], DT);
    let (pv, pp) = (v.perceive(&vehicle, DT), v.perceive(&platform, DT));
    for (i, th) in v.thresholds().into_iter().enumerate() {
        let alone = channel(&pv.0[i], &pp.0[i], th, DT);
        assert_eq!(s.channels[i], alone, "channel {i}");
    }
}
