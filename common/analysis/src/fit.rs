//! Amplitude ratio and phase lead of a sampled sine response: the output
//! projected on `sin Ωt` and `cos Ωt` over whole periods, against an input
//! `A·sin Ωt`.

/// `H` of `output ≈ A·|H|·sin(Ωt + arg H)` fitted over the samples
/// `from..from + periods·(1/(f·dt))` (`t = k·dt`): `(|H|, arg H in degrees,
/// in [0, 360))`.
pub fn ratio_and_lead(
    output: &[f64],
    dt_s: f64,
    f_hz: f64,
    amplitude: f64,
    from: usize,
    periods: usize,
) -> (f64, f64) {
    let om = 2.0 * std::f64::consts::PI * f_hz;
    let per = (1.0 / (f_hz * dt_s)).round() as usize;
    let end = (from + periods * per).min(output.len());
    let (mut s, mut c) = (0.0, 0.0);
    for (k, y) in output.iter().enumerate().take(end).skip(from) {
        let t = k as f64 * dt_s;
        s += y * (om * t).sin();
        c += y * (om * t).cos();
    }
    let n = (end - from).max(1) as f64;
    let (re, im) = (2.0 * s / n, 2.0 * c / n);
    (
        re.hypot(im) / amplitude,
        im.atan2(re).to_degrees().rem_euclid(360.0),
    )
}
