//! Yaw cueing measurements: the yaw channel alone (workspace stage off) on
//! seeded random rides through the bicycle dynamics, for a grid of scale and
//! cutoff: peak and 99th-percentile yaw angle, and how the platform's yaw
//! rate follows the bicycle's (RMS error, correlation, share of frames where
//! a yaw rate above the 1.6 °/s threshold has the wrong sign).
//!
//! `cargo run --release -p hexacue-washout --example yaw_cueing -- [SEEDS] [--set key=value]...`

use hexacue_common::config::Config;
use hexacue_common::constants::FRAME_PERIOD_S as DT;
use hexacue_dynamics::Bicycle;
use hexacue_input::{Scenario, ScenarioFrame};
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutMode};

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let mut sets = Vec::new();
    while let Some(a) = args.next() {
        if a == "--set" {
            sets.push(args.next().unwrap_or_default());
        }
    }
    let base = Config::load(None, &sets).expect("config");
    // The vehicle yaw rate of every ride, once.
    let mut rides = Vec::new();
    for seed in 0..seeds {
        let sc = Scenario::parse(&format!("builtin:random:{seed}"), &base).expect("ride");
        let mut b = Bicycle::new(&base.dynamics).expect("bicycle");
        let n = (sc.duration_s() / DT).round() as usize;
        let mut r = Vec::with_capacity(n);
        for k in 0..n {
            let ScenarioFrame::Driver(d) = sc.sample(k as f64 * DT) else {
                unreachable!()
            };
            r.push(b.step(&d, DT).angular_velocity_rad_s[2]);
        }
        rides.push(r);
    }
    let threshold = 1.6f64.to_radians();
    println!("| yaw scale | cutoff rad/s | peak yaw ° | 99 % yaw ° | RMS yaw rate vehicle / platform / error rad/s | correlation | false cues % |");
    println!("|---|---|---|---|---|---|---|");
    for scale in [0.5, 0.3, 0.25, 0.2] {
        for omega in [1.0, 1.5, 2.0, 3.0] {
            let mut cfg = base.washout.clone();
            cfg.mode = WashoutMode::Fixed;
            cfg.workspace.enabled = false;
            cfg.rotational.scale[2] = scale;
            cfg.rotational.omega_rad_s[2] = omega;
            let rig = StewartPlatform::new(&base.kinematics).expect("rig");
            let mut yaws = Vec::new();
            let (mut sv, mut sp, mut se, mut svp, mut n, mut false_cues) =
                (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for r in &rides {
                let mut w = Washout::new(&cfg, rig.clone(), DT).expect("washout");
                let mut prev = 0.0;
                for &wz in r {
                    let o = w.step(
                        &[0.0, 0.0, hexacue_common::constants::GRAVITY_MPS2],
                        &[0.0, 0.0, wz],
                    );
                    let yaw = o.pose.yaw_rad;
                    let rate = (yaw - prev) / DT;
                    prev = yaw;
                    yaws.push(yaw.abs());
                    sv += wz * wz;
                    sp += rate * rate;
                    se += (rate - wz) * (rate - wz);
                    svp += rate * wz;
                    n += 1.0;
                    if rate.abs() > threshold && rate * wz < 0.0 {
                        false_cues += 1.0;
                    }
                }
            }
            yaws.sort_by(f64::total_cmp);
            let p99 = yaws[(yaws.len() as f64 * 0.99) as usize];
            println!(
                "| {scale} | {omega} | {:.1} | {:.1} | {:.3} / {:.3} / {:.3} | {:.2} | {:.1} |",
                yaws.last().copied().unwrap_or(0.0).to_degrees(),
                p99.to_degrees(),
                (sv / n).sqrt(),
                (sp / n).sqrt(),
                (se / n).sqrt(),
                svp / (sv * sp).sqrt(),
                100.0 * false_cues / n
            );
        }
    }
}
