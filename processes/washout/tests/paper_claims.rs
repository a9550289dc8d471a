//! The paper's claims (Figs. 11/13 and 14/15) on this implementation, with
//! the default washout config (the paper's 2nd-order translational
//! high-pass) and the default Stewart platform, and again with the 3rd-order
//! option. Signals are generated here, and the Fig. 11 claim is also checked
//! on the stack's own `builtin:sine` scenario; the figures are printed
//! (`--nocapture`) for docs/washout.md.

use crate::common;

use common::leg_gap;
use hexacue_common::config::kinematics::KinematicsConfig;
use hexacue_common::config::Config;
use hexacue_common::constants::{FRAME_PERIOD_S as DT, GRAVITY_MPS2 as G};
use hexacue_input::{Scenario, ScenarioFrame};
use hexacue_kinematics::StewartPlatform;
use hexacue_washout::{Washout, WashoutConfig, WashoutMode, WashoutOutput};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The paper's order first (the default), then the 3rd-order option.
const ORDERS: [u8; 2] = [2, 3];

fn rig() -> StewartPlatform {
    StewartPlatform::new(&KinematicsConfig::default()).expect("default rig")
}

fn washout(mode: WashoutMode, order: u8, tweak: impl Fn(&mut WashoutConfig)) -> Washout {
    let mut cfg = WashoutConfig {
        mode,
        ..WashoutConfig::default()
    };
    cfg.translational.order = order;
    tweak(&mut cfg);
    Washout::new(&cfg, rig(), DT).expect("valid config")
}

#[test]
fn the_default_is_the_papers_second_order_filter() {
    assert_eq!(WashoutConfig::default().translational.order, 2);
}

/// Platform acceleration (the translational cue) in the base frame:
/// `a = R·f_felt + g_world`, inverting `f_felt = Rᵀ(a − g_world)`.
fn platform_acceleration(o: &WashoutOutput) -> Vector3<f64> {
    o.pose.rotation() * Vector3::from(o.platform_specific_force_mps2) - Vector3::new(0.0, 0.0, G)
}

struct SineResult {
    ratio: f64,
    lead_deg: f64,
    min_gap_m: f64,
}

/// Run `w` on `motion(t) = (specific force, angular velocity)` for `total_s`,
/// then fit the platform's x acceleration over the last `periods` periods
/// as `H·e^{jΩt}` against `amp·sin(Ωt)`: amplitude ratio `|H|`, phase lead
/// `arg H` in [0°, 360°).
fn fit_x(
    w: &mut Washout,
    motion: impl Fn(f64) -> ([f64; 3], [f64; 3]),
    amp: f64,
    f_hz: f64,
    total_s: f64,
    periods: usize,
) -> SineResult {
    let rig = rig();
    let om = 2.0 * PI * f_hz;
    let per = (1.0 / (f_hz * DT)).round() as usize;
    let total = (total_s / DT).round() as usize;
    let settle = total - periods * per;
    let (mut s, mut c, mut gap) = (0.0, 0.0, f64::INFINITY);
    for k in 0..total {
        let t = k as f64 * DT;
        let (f, rate) = motion(t);
        let o = w.step(&f, &rate);
        gap = gap.min(leg_gap(&rig, &o.pose));
        if k >= settle {
            let a = platform_acceleration(&o).x;
            s += a * (om * t).sin();
            c += a * (om * t).cos();
        }
    }
    let n = (periods * per) as f64;
    let (re, im) = (2.0 * s / n, 2.0 * c / n);
    SineResult {
        ratio: re.hypot(im) / amp,
        lead_deg: im.atan2(re).to_degrees().rem_euclid(360.0),
        min_gap_m: gap,
    }
}

/// `f_x = A·sin(2πf·t)` (plus gravity on z) for 30 s to settle, then 10
/// periods fitted.
fn sine_x(w: &mut Washout, amp: f64, f_hz: f64) -> SineResult {
    let om = 2.0 * PI * f_hz;
    let motion = |t: f64| ([amp * (om * t).sin(), 0.0, G], [0.0; 3]);
    fit_x(w, motion, amp, f_hz, 30.0 + 10.0 / f_hz, 10)
}

/// Fuzzy `r` against `fixed`: larger ratio, smaller lead, no leg past its
/// limit.
fn assert_fuzzy_better(what: &str, fixed: &SineResult, r: &SineResult) {
    assert!(
        r.ratio > fixed.ratio,
        "{what}: ratio {} vs fixed {}",
        r.ratio,
        fixed.ratio
    );
    assert!(
        r.lead_deg < fixed.lead_deg,
        "{what}: lead {} vs fixed {}",
        r.lead_deg,
        fixed.lead_deg
    );
    assert!(
        r.min_gap_m > 0.0 && fixed.min_gap_m > 0.0,
        "{what}: a leg passed its limit (gap fuzzy {} m, fixed {} m)",
        r.min_gap_m,
        fixed.min_gap_m
    );
}

#[test]
fn sine_fuzzy_has_larger_amplitude_and_smaller_phase_lead_within_limits() {
    // 1.5 m/s²: a brisk bicycle acceleration; the fixed filter uses < 20 %
    // of the x stroke on it.
    let amp = 1.5;
    for order in ORDERS {
        for f_hz in [0.1, 0.2, 0.5, 1.0] {
            let fixed = sine_x(&mut washout(WashoutMode::Fixed, order, |_| {}), amp, f_hz);
            let fuzzy = sine_x(&mut washout(WashoutMode::Fuzzy, order, |_| {}), amp, f_hz);
            // The same with K held at the fixed 0.5 (no K rules): the cutoff
            // tuning alone.
            let no_k = |c: &mut WashoutConfig| c.fuzzy.rules.retain(|r| !r.contains("then k_"));
            let cutoff_only = sine_x(&mut washout(WashoutMode::Fuzzy, order, no_k), amp, f_hz);
            println!(
                "order {order}, sine {f_hz} Hz, {amp} m/s²: fixed ratio {:.3} lead {:.1}° gap {:.3} m | fuzzy ratio {:.3} lead {:.1}° gap {:.3} m | fuzzy, K fixed: ratio {:.3} lead {:.1}° gap {:.3} m",
                fixed.ratio, fixed.lead_deg, fixed.min_gap_m, fuzzy.ratio, fuzzy.lead_deg, fuzzy.min_gap_m,
                cutoff_only.ratio, cutoff_only.lead_deg, cutoff_only.min_gap_m
            );
            for (name, r) in [("fuzzy", &fuzzy), ("fuzzy, K fixed", &cutoff_only)] {
                assert_fuzzy_better(&format!("order {order}, {f_hz} Hz, {name}"), &fixed, r);
            }
        }
    }
}

/// Fig. 11 on the stack's shipped `builtin:sine` scenario (its default
/// frequency and amplitude), whole length, the last 10 periods fitted.
#[test]
fn builtin_sine_scenario_fuzzy_has_larger_amplitude_and_smaller_phase_lead() {
    let cfg = Config::default();
    let scenario = Scenario::builtin("sine", &cfg).expect("built-in sine");
    let (f_hz, amp) = (cfg.sim.sine.frequency_hz, cfg.sim.sine.amplitude_mps2);
    assert_eq!(cfg.sim.sine.axis, "x", "the fit below is on x");
    let motion = |t: f64| match scenario.sample(t) {
        ScenarioFrame::Motion(m) => (m.specific_force_mps2, m.angular_velocity_rad_s),
        ScenarioFrame::Driver(_) => panic!("builtin:sine gives vehicle motion"),
    };
    let run = |mode: WashoutMode| {
        let mut cfg = cfg.washout.clone();
        cfg.mode = mode;
        let mut w = Washout::new(&cfg, rig(), DT).expect("default washout");
        fit_x(&mut w, motion, amp, f_hz, scenario.duration_s(), 10)
    };
    let (fixed, fuzzy) = (run(WashoutMode::Fixed), run(WashoutMode::Fuzzy));
    println!(
        "builtin:sine ({f_hz} Hz, {amp} m/s², {} s): fixed ratio {:.3} lead {:.1}° gap {:.3} m | fuzzy ratio {:.3} lead {:.1}° gap {:.3} m",
        scenario.duration_s(),
        fixed.ratio, fixed.lead_deg, fixed.min_gap_m, fuzzy.ratio, fuzzy.lead_deg, fuzzy.min_gap_m
    );
    assert_fuzzy_better("builtin:sine", &fixed, &fuzzy);
}

/// Tilt after the asin and the rate limit for the step scenario, deg,
/// positive in the direction that shows the acceleration.
struct StepResult {
    /// Tilt at the end of the acceleration phase.
    accel_final_deg: f64,
    /// Time from the onset until |tilt| first reaches 90 % of `accel_final`.
    reach_s: f64,
    /// Tilt at the end of the deceleration phase.
    decel_final_deg: f64,
    /// Time from the reversal until the tilt first reaches 90 % of
    /// `decel_final`.
    reverse_s: f64,
    /// Time from the end of the deceleration until |tilt| is within 10 % of
    /// |decel_final| of neutral and stays there to the end.
    return_s: f64,
    min_gap_m: f64,
}

/// Rest 1 s, `+A` on `axis` for 8 s, `−A` for 8 s, rest for 13 s.
fn step(w: &mut Washout, axis: usize, amp: f64) -> StepResult {
    let rig = rig();
    let (on, rev, off, end) = (1.0, 9.0, 17.0, 30.0);
    let mut trace = Vec::new();
    let mut gap = f64::INFINITY;
    for k in 0..(end / DT) as usize {
        let t = k as f64 * DT;
        let mut f = [0.0, 0.0, G];
        if (on..rev).contains(&t) {
            f[axis] += amp;
        } else if (rev..off).contains(&t) {
            f[axis] -= amp;
        }
        let o = w.step(&f, &[0.0; 3]);
        gap = gap.min(leg_gap(&rig, &o.pose));
        // Forward acceleration pitches nose-up (pitch < 0); leftward rolls +.
        let tilt = if axis == 0 {
            -o.pose.pitch_rad
        } else {
            o.pose.roll_rad
        };
        trace.push((t, tilt.to_degrees()));
    }
    let at = |time: f64| {
        trace
            .iter()
            .rev()
            .find(|(t, _)| *t < time)
            .map_or(f64::NAN, |x| x.1)
    };
    let accel_final = at(rev);
    let decel_final = at(off);
    let first = |from: f64, ok: &dyn Fn(f64) -> bool| {
        trace
            .iter()
            .find(|(t, v)| *t >= from && ok(*v))
            .map_or(f64::INFINITY, |(t, _)| t - from)
    };
    let reach_s = first(on, &|v| v >= 0.9 * accel_final);
    let reverse_s = first(rev, &|v| v <= 0.9 * decel_final);
    let band = 0.1 * decel_final.abs();
    let last_out = trace
        .iter()
        .rev()
        .find(|(_, v)| v.abs() > band)
        .map_or(off, |(t, _)| *t);
    StepResult {
        accel_final_deg: accel_final,
        reach_s,
        decel_final_deg: decel_final,
        reverse_s,
        return_s: (last_out + DT - off).max(0.0),
        min_gap_m: gap,
    }
}

fn print_step(order: u8, axis: usize, name: &str, r: &StepResult) {
    println!(
        "order {order}, step axis {axis} ±3 m/s², {name}: tilt {:.2}° reached (90 %) in {:.2} s; reversed to {:.2}° in {:.2} s; back within 10 % in {:.2} s; min leg gap {:.3} m",
        r.accel_final_deg, r.reach_s, r.decel_final_deg, r.reverse_s, r.return_s, r.min_gap_m
    );
}

/// Fig. 14/15 with the default tuning (tilt rate 3–5 deg/s, within the
/// paper's 1–5): fuzzy mode reaches the target tilt sooner and reverses
/// sooner, for a smaller target (smaller K, §5.2). Its return to neutral is
/// faster only because the slowest fuzzy tilt rate is not below the fixed
/// one (with a 2 deg/s VS it was slower; see the next test).
#[test]
fn step_fuzzy_reaches_the_target_tilt_sooner_and_reverses_sooner() {
    for order in ORDERS {
        for axis in [0, 1] {
            let fixed = step(&mut washout(WashoutMode::Fixed, order, |_| {}), axis, 3.0);
            let fuzzy = step(&mut washout(WashoutMode::Fuzzy, order, |_| {}), axis, 3.0);
            for (name, r) in [("fixed", &fixed), ("fuzzy", &fuzzy)] {
                print_step(order, axis, name, r);
                // The tilt shows the acceleration with the right sign, then
                // the deceleration with the opposite one.
                assert!(
                    r.accel_final_deg > 1.0 && r.decel_final_deg < -1.0,
                    "order {order} {name}: {} / {}",
                    r.accel_final_deg,
                    r.decel_final_deg
                );
                assert!(
                    r.min_gap_m > 0.0,
                    "order {order} axis {axis} {name}: a leg passed its limit by {} m",
                    -r.min_gap_m
                );
            }
            let what = format!("order {order} axis {axis}");
            assert!(
                fuzzy.reach_s < fixed.reach_s,
                "{what}: reach {} vs {}",
                fuzzy.reach_s,
                fixed.reach_s
            );
            assert!(
                fuzzy.reverse_s < fixed.reverse_s,
                "{what}: reverse {} vs {}",
                fuzzy.reverse_s,
                fixed.reverse_s
            );
            // §5.2: the price is a smaller target specific force (smaller K).
            assert!(fuzzy.accel_final_deg < fixed.accel_final_deg, "{what}");
        }
    }
}

/// The paper's "returns faster" holds when the small-LFSF tilt rate (VS) is
/// not below the fixed rate: with the tilt-rate range 3–5 deg/s (still
/// within the paper's 1–5) the fuzzy tilt returns to neutral sooner than the
/// fixed one, thanks to its smaller target.
#[test]
fn step_fuzzy_returns_faster_when_its_slowest_tilt_rate_is_the_fixed_rate() {
    for order in ORDERS {
        for axis in [0, 1] {
            let fixed_cfg = WashoutConfig::default();
            let vs_fixed = |c: &mut WashoutConfig| {
                c.fuzzy.outputs.tilt_rate_limit_deg_s.min = fixed_cfg.tilt.rate_limit_deg_s;
            };
            let fixed = step(&mut washout(WashoutMode::Fixed, order, |_| {}), axis, 3.0);
            let fuzzy = step(&mut washout(WashoutMode::Fuzzy, order, vs_fixed), axis, 3.0);
            print_step(order, axis, "fuzzy with tilt rate 3-5 deg/s", &fuzzy);
            assert!(
                fuzzy.return_s < fixed.return_s,
                "order {order} axis {axis}: return {} vs {}",
                fuzzy.return_s,
                fixed.return_s
            );
            assert!(fuzzy.reach_s < fixed.reach_s && fuzzy.min_gap_m > 0.0);
        }
    }
}
