//! The cue benchmark's ride set, the bench's JSON, the CMA-ES and the
//! washout tuner (kept short: these run in debug builds).

use hexacue_common::config::washout::WashoutMode;
use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::wire::VehicleMotion;
use hexacue_input::{Scenario, ScenarioFrame};
use hexacue_sim::bench_cue::{bench, run_ride, variants, MAX_LEG_USE};
use hexacue_sim::cmaes::Cmaes;
use hexacue_sim::rides::{ride_set, select, Split, CUE_SET_V1};
use hexacue_sim::tune::{preset_text, tune, Budget, Space, TuneMode, TuneOptions};

fn motion(sc: &Scenario, t: f64) -> VehicleMotion {
    match sc.sample(t) {
        ScenarioFrame::Motion(m) => m,
        ScenarioFrame::Driver(_) => panic!("{}: expected vehicle motion", sc.name()),
    }
}

#[test]
fn every_ride_is_deterministic_and_of_its_stated_length() {
    let cfg = Config::default();
    let set = ride_set(CUE_SET_V1).expect("set");
    // Lengths as documented (docs/cueing.md, rides.rs).
    let stated: [(&str, f64); 15] = [
        ("figure6", 60.0),
        ("sine", 40.0),
        ("step", 30.0),
        ("random:1", 60.0),
        ("random:2", 60.0),
        ("surge-trap-0.5", 10.0),
        ("sway-trap-0.5", 10.0),
        ("surge-pulse-1.0", 8.0),
        ("car-a", 40.0),
        ("random:3", 60.0),
        ("random:4", 60.0),
        ("surge-trap-1.0", 10.0),
        ("sway-trap-1.0", 10.0),
        ("sway-pulse-1.0", 8.0),
        ("car-b", 40.0),
    ];
    assert_eq!(set.len(), stated.len());
    for (ride, (name, secs)) in set.iter().zip(stated) {
        assert_eq!(ride.name, name);
        let a = ride.scenario(&cfg).expect("scenario");
        let b = ride.scenario(&cfg).expect("scenario");
        assert_eq!(a, b, "{name}: built twice, the same scenario");
        assert_eq!(
            ride.frames(&cfg).expect("frames"),
            (secs / FRAME_PERIOD_S).round() as usize,
            "{name}"
        );
    }
    let train: f64 = set
        .iter()
        .filter(|r| r.split == Split::Train)
        .map(|r| r.frames(&cfg).expect("frames") as f64 * FRAME_PERIOD_S)
        .sum();
    let held: f64 = set
        .iter()
        .filter(|r| r.split == Split::Held)
        .map(|r| r.frames(&cfg).expect("frames") as f64 * FRAME_PERIOD_S)
        .sum();
    assert_eq!((train.round(), held.round()), (318.0, 188.0));
}

#[test]
fn the_trapezoid_pulse_and_car_rides_are_what_they_say() {
    let cfg = Config::default();
    let set = ride_set(CUE_SET_V1).expect("set");
    let get = |n: &str| {
        set.iter()
            .find(|r| r.name == n)
            .expect(n)
            .scenario(&cfg)
            .expect("scenario")
    };
    let trap = get("surge-trap-0.5");
    for (t, fx) in [(0.5, 0.0), (1.5, 0.25), (2.5, 0.5), (3.5, 0.25), (6.0, 0.0)] {
        let m = motion(&trap, t);
        assert!((m.specific_force_mps2[0] - fx).abs() < 1e-9, "t {t}: {m:?}");
        assert_eq!(m.specific_force_mps2[1], 0.0);
    }
    let sway = get("sway-trap-1.0");
    assert!((motion(&sway, 2.0).specific_force_mps2[1] - 1.0).abs() < 1e-9);
    let pulse = get("surge-pulse-1.0");
    let on = (0..400)
        .filter(|k| motion(&pulse, *k as f64 * FRAME_PERIOD_S).specific_force_mps2[0] > 0.99)
        .count();
    assert_eq!(
        on, 26,
        "0.5 s at 1 m/s² (26 frames from 1.02 to 1.52 s inclusive)"
    );
    // The car brakes (f_x < 0), corners both ways, turns (yaw rate) with the
    // lateral force's sign.
    let car = get("car-a");
    let frames: Vec<VehicleMotion> = (0..2000)
        .map(|k| motion(&car, k as f64 * FRAME_PERIOD_S))
        .collect();
    let min_fx = frames
        .iter()
        .map(|m| m.specific_force_mps2[0])
        .fold(0.0, f64::min);
    assert!((min_fx + 6.0).abs() < 0.05, "hard brake 6 m/s²: {min_fx}");
    assert!(frames.iter().any(|m| m.specific_force_mps2[1] > 2.9));
    assert!(frames.iter().any(|m| m.specific_force_mps2[1] < -2.9));
    for m in &frames {
        let (fy, wz) = (m.specific_force_mps2[1], m.angular_velocity_rad_s[2]);
        assert!(fy * wz >= 0.0, "yaw rate with the lateral force: {m:?}");
    }
}

#[test]
fn the_bench_json_has_every_field() {
    let cfg = Config::default();
    let set = ride_set(CUE_SET_V1).expect("set");
    let rides = select(set, &["surge-pulse-1.0".into(), "sway-pulse-1.0".into()]).expect("rides");
    let v = variants(&cfg, &["fixed".into(), "fuzzy".into()], &[]).expect("variants");
    let report = bench(CUE_SET_V1, &rides, &v, 2).expect("bench");
    let json: serde_json::Value = serde_json::to_value(&report).expect("json");
    for key in ["ride_set", "rides", "variants", "rows", "threads", "wall_s"] {
        assert!(json.get(key).is_some(), "top-level `{key}`");
    }
    let rows = json["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 4, "2 rides × 2 variants");
    for row in rows {
        for key in [
            "ride",
            "split",
            "variant",
            "frames",
            "fitness",
            "sum_rms",
            "channels",
            "false_cues",
            "leg_use_peak",
            "leg_use_rms",
            "limit_frames",
            "interventions",
            "feasible",
            "washout_time",
        ] {
            assert!(row.get(key).is_some(), "row `{key}`: {row}");
        }
        let ch = row["channels"].as_array().expect("channels");
        assert_eq!(ch.len(), 6);
        for c in ch {
            for key in [
                "channel",
                "rms_error",
                "peak_error",
                "correlation",
                "delay_s",
                "false_cues",
                "false_cue_s",
            ] {
                assert!(c.get(key).is_some(), "channel `{key}`");
            }
        }
        let t = &row["washout_time"];
        for key in ["frames", "mean_us", "p50_us", "p99_us", "p999_us", "max_us"] {
            assert!(t.get(key).is_some(), "washout_time `{key}`");
        }
        assert_eq!(t["frames"], row["frames"], "every frame timed");
        assert!(t["max_us"].as_f64().expect("max") > 0.0);
    }
    for v in json["variants"].as_array().expect("variants") {
        for key in [
            "variant",
            "train_mean_fitness",
            "held_mean_fitness",
            "feasible_rides",
            "rides",
            "leg_use_peak",
            "washout_time",
        ] {
            assert!(v.get(key).is_some(), "variant `{key}`");
        }
    }
    // The same rides give the same scores (all but the times).
    let again = bench(CUE_SET_V1, &rides, &v, 1).expect("bench");
    for (a, b) in report.rows.iter().zip(&again.rows) {
        assert_eq!(a.fitness, b.fitness);
        assert_eq!(a.leg_use_peak, b.leg_use_peak);
    }
    let md = hexacue_sim::bench_cue::markdown(&report);
    assert!(md.contains("| sway-pulse-1.0 | held-out | fuzzy |"), "{md}");
}

#[test]
fn variants_take_modes_and_presets_and_name_bad_ones() {
    let cfg = Config::default();
    let e = variants(&cfg, &["classic".into()], &[]).expect_err("unknown mode");
    assert!(format!("{e:#}").contains("classic"), "{e:#}");
    let e = variants(&cfg, &[], &["nofile".into()]).expect_err("no =");
    assert!(e.to_string().contains("NAME=FILE"), "{e}");
    assert!(variants(&cfg, &["fixed".into(), "fixed".into()], &[]).is_err());
}

/// Minimize a rotated ellipsoid (condition 10⁴) in 6 dimensions.
#[test]
fn cmaes_minimizes_a_rotated_ellipsoid_and_rosenbrock() {
    let n = 6;
    // A fixed rotation: Householder reflections of two vectors.
    let rot = |x: &[f64]| -> Vec<f64> {
        let mut y = x.to_vec();
        for v in [
            [1.0, 2.0, -1.0, 0.5, 0.3, -2.0],
            [0.2, -1.0, 1.5, 1.0, -0.7, 0.4],
        ] {
            let vv: f64 = v.iter().map(|a| a * a).sum();
            let d: f64 = y.iter().zip(&v).map(|(a, b)| a * b).sum();
            for i in 0..n {
                y[i] -= 2.0 * d / vv * v[i];
            }
        }
        y
    };
    let ellipsoid = |x: &[f64]| -> f64 {
        rot(x)
            .iter()
            .enumerate()
            .map(|(i, y)| 10f64.powf(4.0 * i as f64 / (n - 1) as f64) * (y - 1.0).powi(2))
            .sum()
    };
    let rosenbrock = |x: &[f64]| -> f64 {
        (0..n - 1)
            .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
            .sum()
    };
    for (name, f, gens, tol) in [
        ("ellipsoid", &ellipsoid as &dyn Fn(&[f64]) -> f64, 400, 1e-8),
        ("rosenbrock", &rosenbrock, 1500, 1e-8),
    ] {
        let mut es = Cmaes::new(&vec![-1.0; n], 0.5, None, 3);
        let mut best = f64::INFINITY;
        for _ in 0..gens {
            let xs = es.ask();
            let fs: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            let mut order: Vec<usize> = (0..xs.len()).collect();
            order.sort_by(|&a, &b| fs[a].total_cmp(&fs[b]));
            best = best.min(fs[order[0]]);
            es.tell(&order);
            if best < tol {
                break;
            }
        }
        assert!(
            best < tol,
            "{name}: best {best} after {} generations",
            es.generation()
        );
    }
}

#[test]
fn cmaes_is_reproducible_from_its_seed() {
    let run = |seed| {
        let mut es = Cmaes::new(&[0.3, 0.7], 0.2, Some(6), seed);
        for _ in 0..5 {
            let xs = es.ask();
            let mut order: Vec<usize> = (0..xs.len()).collect();
            order.sort_by(|&a, &b| xs[a][0].total_cmp(&xs[b][0]));
            es.tell(&order);
        }
        es.mean().to_vec()
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

fn scenarios(cfg: &Config, names: &[&str]) -> Vec<Scenario> {
    let set = ride_set(CUE_SET_V1).expect("set");
    names
        .iter()
        .map(|n| {
            set.iter()
                .find(|r| r.name == *n)
                .expect(n)
                .scenario(cfg)
                .expect("scenario")
        })
        .collect()
}

fn opts(mode: TuneMode, gens: usize) -> TuneOptions {
    TuneOptions {
        mode,
        budget: Budget::Generations(gens),
        max_seconds: None,
        seed: 11,
        population: Some(8),
        sigma: 0.25,
        threads: 2,
    }
}

#[test]
fn the_tuner_improves_a_deliberately_bad_fixed_start() {
    // Scales near the lower bound and stiff cutoffs: almost no cue.
    let cfg = Config::default()
        .with_sets(&[
            "washout.translational.scale=[0.06,0.06,0.06]".into(),
            "washout.translational.omega_rad_s=[12.0,12.0,12.0]".into(),
            "washout.rotational.scale=[0.03,0.03,0.03]".into(),
        ])
        .expect("bad start");
    let train = scenarios(&cfg, &["surge-pulse-1.0", "sway-trap-0.5"]);
    let out = tune(&cfg, &train, &opts(TuneMode::Fixed, 4), |_| {}).expect("tune");
    let best = out.best.expect("a feasible preset");
    assert!(out.start.feasible());
    assert!(
        best.fitness > 1.1 * out.start.fitness,
        "tuned {} vs start {}",
        best.fitness,
        out.start.fitness
    );
    assert_eq!(best.config.washout.mode, WashoutMode::Fixed);
    assert_eq!(out.evaluations, 1 + 4 * 8);
    assert_eq!(out.rides_evaluated, 2 * out.evaluations);
    // Its scores are those of a fresh run of the preset: re-run, compare.
    for (sc, r) in train.iter().zip(&best.rides) {
        let again = run_ride(&best.config, sc.clone(), false).expect("ride");
        assert_eq!(again.scores.fitness, r.scores.fitness);
    }
}

#[test]
fn the_tuner_never_returns_a_preset_that_breaks_a_constraint() {
    // An infeasible start: full scale, slow high-pass, on a rig whose
    // supervisor allows little leg speed — the start breaks the limits
    // on the step and the trapezoid.
    let cfg = Config::default()
        .with_sets(&[
            "washout.translational.scale=[1.5,1.5,1.5]".into(),
            "washout.translational.omega_rad_s=[0.6,0.6,0.6]".into(),
            "washout.rotational.scale=[1.4,1.4,1.4]".into(),
            "washout.rotational.omega_rad_s=[0.15,0.15,0.15]".into(),
        ])
        .expect("wild start");
    let train = scenarios(&cfg, &["surge-trap-1.0", "sway-pulse-1.0"]);
    for mode in [TuneMode::Fixed, TuneMode::Fuzzy] {
        let out = tune(&cfg, &train, &opts(mode, 3), |_| {}).expect("tune");
        if mode == TuneMode::Fixed {
            assert!(!out.start.feasible(), "the start must break a constraint");
        }
        if let Some(best) = out.best {
            // Checked afresh, not from the tuner's own record.
            for sc in &train {
                let r = run_ride(&best.config, sc.clone(), false).expect("ride");
                assert_eq!(r.limit_frames, 0, "{mode:?} {}", sc.name());
                assert_eq!(r.interventions, 0, "{mode:?} {}", sc.name());
                assert!(r.peak_leg_use() <= MAX_LEG_USE, "{mode:?} {}", sc.name());
            }
        }
    }
    // A rig on which nothing can be feasible: a supervisor jerk limit of
    // 0.1 m/s³ and no workspace stage to hold the washout to it, on a
    // pulse with one-frame edges (at the smallest scale of the space, 0.05,
    // a leg jerk of the order of 2.5 m/s³): every candidate makes the
    // supervisor intervene, and the tuner returns no preset.
    let tight = Config::default()
        .with_sets(&[
            "graph.supervisor.leg_jerk_max_mps3=0.1".into(),
            "washout.workspace.leg_jerk_max_mps3=0.1".into(),
            "washout.workspace.enabled=false".into(),
        ])
        .expect("tight");
    let train = scenarios(&tight, &["surge-pulse-1.0"]);
    let out = tune(&tight, &train, &opts(TuneMode::Fixed, 2), |_| {}).expect("tune");
    assert!(
        out.best.is_none(),
        "nothing is feasible at 0.1 m/s³ of leg jerk"
    );
}

#[test]
fn a_tuned_preset_round_trips_through_config_loading() {
    let cfg = Config::default();
    let space = Space::new(TuneMode::Fuzzy);
    // A point of the space away from the default.
    let u: Vec<f64> = (0..space.dim()).map(|i| (i as f64 * 0.37) % 1.0).collect();
    let (v, outside) = space.denormalize(&u);
    assert_eq!(outside, 0.0);
    let mut tuned = cfg.clone();
    tuned.washout = space.apply(&cfg.washout, &v);
    tuned
        .validate()
        .expect("a point of the space is a valid config");
    let text = preset_text(&tuned, "test preset\nsecond line").expect("text");
    assert!(
        text.starts_with("# test preset\n# second line\n[washout]"),
        "{text}"
    );
    // As `hexacue ctl preset load` checks it, and as --config loads it.
    let loaded = Config::default()
        .with_section("washout", &text, "preset")
        .expect("ctl preset load");
    assert_eq!(loaded.washout, tuned.washout);
    let dir = std::env::temp_dir().join(format!("hexacue-tune-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("tuned.toml");
    std::fs::write(&path, &text).expect("write");
    let via_file = Config::load(Some(&path), &[]).expect("--config");
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(via_file.washout, tuned.washout);
    // And the fixed space's values come back out of the section.
    let fixed = Space::new(TuneMode::Fixed);
    let w = fixed.apply(&cfg.washout, &fixed.denormalize(&u[..fixed.dim()]).0);
    let vals = fixed.values_of(&w);
    for (a, b) in vals.iter().zip(fixed.denormalize(&u[..fixed.dim()]).0) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn bad_options_are_usage_errors_naming_what_is_allowed() {
    use hexacue_common::UsageError;
    for s in ["0", "x", "10q", "", "g"] {
        let e = Budget::parse(s).expect_err(s);
        assert!(e.downcast_ref::<UsageError>().is_some(), "{s}: {e}");
        assert!(e.to_string().contains("40g"), "{e}");
    }
    assert_eq!(Budget::parse("40g").expect("gens"), Budget::Generations(40));
    assert_eq!(
        Budget::parse("400").expect("evals"),
        Budget::Evaluations(400)
    );
    let set = ride_set(CUE_SET_V1).expect("set");
    let e = select(set, &["nope".into()]).expect_err("ride");
    assert!(e.downcast_ref::<UsageError>().is_some(), "{e}");
    let e = ride_set("cue-set-v9").expect_err("set");
    assert!(e.to_string().contains(CUE_SET_V1), "{e}");
    let e = variants(&Config::default(), &[], &["a=/nonexistent/x.toml".into()]).expect_err("file");
    assert!(e.downcast_ref::<UsageError>().is_some(), "{e}");
}
