//! Position demand of one axis: CSP interpolation of the cyclic setpoints,
//! the position-reference smoothing filter, hold, and the stopping ramp of
//! quick stop / fault reaction.
//!
//! **Interpolation** (cyclic synchronous position, linear as CiA 402
//! interpolation type 0): when a setpoint arrives, the raw demand moves in a
//! straight line from where it is *now* to the new setpoint over one nominal
//! frame period `T`, at constant velocity `(target − now) / T` (limited to
//! the maximum speed), then holds there if the next setpoint is late. With
//! setpoints every `T` it passes through each setpoint one frame after it
//! arrived; the caller may give a segment another length (the servo
//! process ends each on the frame grid, [`crate::realtime`]). If the next
//! setpoint is late, the raw demand does not stop dead: it carries on at
//! its velocity for up to `servo.control.setpoint_extrapolation_s` (the
//! setpoint extrapolation of field-bus drives: a setpoint that comes late
//! finds the demand where the motion would have taken it), then
//! decelerates at the quick-stop rate, until a setpoint arrives (then a new
//! segment starts from where it is) or the command watchdog stops the axis.
//! The extrapolation turns into the deceleration early enough that the
//! demand stops inside the software position limits.
//!
//! **Smoothing**: the raw demand then goes through a moving average over
//! `W = servo.control.reference_smoothing_s` (one frame by default), the
//! "position reference smoothing" of industrial drives fed coarse cycles.
//! Linear interpolation convolved with a one-frame box is the quadratic
//! B-spline of the setpoints: velocity continuous (no 50 Hz current spikes
//! at the frame boundaries), acceleration piecewise constant, no overshoot,
//! and `W/2` of extra delay. The velocity feed-forward is its exact
//! derivative `(x(t) − x(t−W)) / W`. `W = 0` gives the plain linear demand.
//!
//! Total delay from setpoint to demand: `T + W/2` = 30 ms by default.

/// What the raw demand generator is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Linear segment towards `target_m`, or holding at it.
    Csp { target_m: f64 },
    /// Setpoint late: the raw demand carries on at its velocity for
    /// `left_s` more.
    Extrapolate { left_s: f64 },
    /// Setpoint late for longer: the raw demand decelerates at the coast
    /// rate.
    Coast,
    /// Decelerating at `decel_mps2` to standstill (bypasses the filter).
    Ramp { decel_mps2: f64 },
}

/// Moving average over the last `n` substeps without allocation per step.
/// The oldest `fill` entries are implicitly `fill_value` (an O(1) reset).
#[derive(Debug, Clone, PartialEq)]
struct MovingAverage {
    buf: Vec<f64>,
    head: usize,
    sum: f64,
    fill: usize,
    fill_value: f64,
}

impl MovingAverage {
    fn new(n: usize, value: f64) -> Self {
        MovingAverage {
            buf: vec![value; n.max(1)],
            head: 0,
            sum: value * n.max(1) as f64,
            fill: n.max(1),
            fill_value: value,
        }
    }

    fn len(&self) -> usize {
        self.buf.len()
    }

    fn reset(&mut self, value: f64) {
        self.fill = self.buf.len();
        self.fill_value = value;
        self.sum = value * self.buf.len() as f64;
    }

    /// Push `x`; returns the value that left the window.
    #[inline]
    fn push(&mut self, x: f64) -> f64 {
        let old = if self.fill > 0 {
            self.fill -= 1;
            self.fill_value
        } else {
            self.buf[self.head]
        };
        self.buf[self.head] = x;
        self.head += 1;
        self.sum += x - old;
        if self.head == self.buf.len() {
            self.head = 0;
            // Re-sum once per window so rounding cannot accumulate.
            if self.fill == 0 {
                self.sum = self.buf.iter().sum();
            }
        }
        old
    }

    fn mean(&self) -> f64 {
        self.sum / self.buf.len() as f64
    }
}

/// Demand generator (leg units: m, m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Demand {
    mode: Mode,
    raw_pos_m: f64,
    raw_vel_mps: f64,
    filter: Option<MovingAverage>,
    coast_decel_mps2: f64,
    extrapolation_s: f64,
    /// Software position limits the extrapolation stops inside, m.
    limits_m: (f64, f64),
    /// Velocity of the present segment, m/s (the raw demand's velocity
    /// approaches it at no more than `accel_max_mps2`).
    seg_vel_mps: f64,
    accel_max_mps2: f64,
    /// Demand position (after smoothing), m.
    pub pos_m: f64,
    /// Demand velocity (after smoothing), m/s.
    pub vel_mps: f64,
    /// The last segment was slowed by the speed limit.
    pub speed_limited: bool,
}

impl Demand {
    /// A generator holding at `pos_m`, smoothing over `window` substeps
    /// (0 or 1 = no smoothing), decelerating at `coast_decel_mps2` when a
    /// setpoint is late (no extrapolation: see [`Demand::extrapolating`]).
    /// Allocates the filter once.
    pub fn new(pos_m: f64, window: usize, coast_decel_mps2: f64) -> Self {
        Demand {
            mode: Mode::Csp { target_m: pos_m },
            raw_pos_m: pos_m,
            raw_vel_mps: 0.0,
            filter: (window > 1).then(|| MovingAverage::new(window, pos_m)),
            coast_decel_mps2,
            extrapolation_s: 0.0,
            limits_m: (f64::NEG_INFINITY, f64::INFINITY),
            seg_vel_mps: 0.0,
            accel_max_mps2: f64::INFINITY,
            pos_m,
            vel_mps: 0.0,
            speed_limited: false,
        }
    }

    /// Carry on at the velocity for up to `extrapolation_s` when a setpoint
    /// is late, turning into the deceleration in time to stop inside
    /// `limits_m` (min, max).
    pub fn extrapolating(mut self, extrapolation_s: f64, limits_m: (f64, f64)) -> Self {
        self.extrapolation_s = extrapolation_s.max(0.0);
        self.limits_m = limits_m;
        self
    }

    /// Change the raw demand's velocity at no more than `accel_max_mps2`
    /// (0 or less: no limit) when a segment starts at another velocity
    /// than the last one's: a setpoint that comes late or early then costs
    /// a bounded acceleration, and the position it lost is made up by the
    /// next segments.
    pub fn accelerating_at_most(mut self, accel_max_mps2: f64) -> Self {
        self.accel_max_mps2 = if accel_max_mps2 > 0.0 {
            accel_max_mps2
        } else {
            f64::INFINITY
        };
        self
    }

    /// Hold at `pos_m` from now on (O(1), no allocation).
    pub fn hold(&mut self, pos_m: f64) {
        self.mode = Mode::Csp { target_m: pos_m };
        self.raw_pos_m = pos_m;
        self.raw_vel_mps = 0.0;
        self.seg_vel_mps = 0.0;
        if let Some(f) = self.filter.as_mut() {
            f.reset(pos_m);
        }
        self.pos_m = pos_m;
        self.vel_mps = 0.0;
        self.speed_limited = false;
    }

    /// A new setpoint: the raw demand moves to `target_m` over `period_s`,
    /// no faster than `vmax_mps`.
    pub fn set_target(&mut self, target_m: f64, period_s: f64, vmax_mps: f64) {
        if self.ramping() {
            return;
        }
        let v = (target_m - self.raw_pos_m) / period_s;
        self.speed_limited = v.abs() > vmax_mps;
        self.seg_vel_mps = v.clamp(-vmax_mps, vmax_mps);
        if self.accel_max_mps2.is_infinite() {
            self.raw_vel_mps = self.seg_vel_mps;
        }
        self.mode = Mode::Csp { target_m };
    }

    /// Start decelerating from `(pos_m, vel_mps)` at `decel_mps2`.
    pub fn start_ramp(&mut self, pos_m: f64, vel_mps: f64, decel_mps2: f64) {
        self.pos_m = pos_m;
        self.vel_mps = vel_mps;
        self.raw_pos_m = pos_m;
        self.raw_vel_mps = vel_mps;
        self.mode = Mode::Ramp { decel_mps2 };
    }

    /// True while ramping down.
    pub fn ramping(&self) -> bool {
        matches!(self.mode, Mode::Ramp { .. })
    }

    /// Advance by `dt`.
    #[inline]
    pub fn advance(&mut self, dt: f64) {
        match self.mode {
            Mode::Csp { target_m } => {
                if self.accel_max_mps2.is_finite() {
                    let dv = self.accel_max_mps2 * dt;
                    self.raw_vel_mps += (self.seg_vel_mps - self.raw_vel_mps).clamp(-dv, dv);
                    self.brake_before_the_limits(dt);
                }
                if self.raw_vel_mps != 0.0 {
                    let next = self.raw_pos_m + self.raw_vel_mps * dt;
                    let heading = if self.seg_vel_mps != 0.0 {
                        self.seg_vel_mps
                    } else {
                        self.raw_vel_mps
                    };
                    if (next - target_m) * heading >= 0.0
                        && (next - target_m) * self.raw_vel_mps >= 0.0
                    {
                        // Segment done; the next setpoint is due now. Until
                        // it comes, carry on (extrapolate, then decelerate).
                        self.raw_pos_m = target_m;
                        self.mode = if self.extrapolation_s > 0.0 {
                            Mode::Extrapolate {
                                left_s: self.extrapolation_s,
                            }
                        } else {
                            Mode::Coast
                        };
                    } else {
                        self.raw_pos_m = next;
                    }
                }
                self.filter_output(dt);
            }
            Mode::Extrapolate { left_s } => {
                let next = self.raw_pos_m + self.raw_vel_mps * dt;
                // Decelerating from `next` must stop inside the limits.
                let stop =
                    next + 0.5 * self.raw_vel_mps * self.raw_vel_mps.abs() / self.coast_decel_mps2;
                if left_s <= 0.0 || stop <= self.limits_m.0 || stop >= self.limits_m.1 {
                    self.mode = Mode::Coast;
                    self.advance(dt);
                    return;
                }
                self.raw_pos_m = next;
                self.mode = Mode::Extrapolate {
                    left_s: left_s - dt,
                };
                self.filter_output(dt);
            }
            Mode::Coast => {
                let (p, v) =
                    decelerate(self.raw_pos_m, self.raw_vel_mps, self.coast_decel_mps2, dt);
                self.raw_pos_m = p;
                self.raw_vel_mps = v;
                self.filter_output(dt);
            }
            Mode::Ramp { decel_mps2 } => {
                let (p, v) = decelerate(self.pos_m, self.vel_mps, decel_mps2, dt);
                self.pos_m = p;
                self.vel_mps = v;
            }
        }
    }

    /// With the acceleration limited, the raw demand may run past a
    /// target that stops abruptly; it never runs past the software limits:
    /// within the stopping distance of one it decelerates as hard as
    /// stopping there takes.
    #[inline]
    fn brake_before_the_limits(&mut self, dt: f64) {
        let v = self.raw_vel_mps;
        let room = if v > 0.0 {
            self.limits_m.1 - self.raw_pos_m
        } else {
            self.raw_pos_m - self.limits_m.0
        };
        if v == 0.0 || !room.is_finite() {
            return;
        }
        let need = v * v / (2.0 * room.max(1e-6));
        if need >= self.accel_max_mps2 {
            let dv = need * dt;
            self.raw_vel_mps = if v.abs() <= dv {
                0.0
            } else {
                v - dv * v.signum()
            };
        }
    }

    #[inline]
    fn filter_output(&mut self, dt: f64) {
        match self.filter.as_mut() {
            Some(f) => {
                let old = f.push(self.raw_pos_m);
                self.pos_m = f.mean();
                self.vel_mps = (self.raw_pos_m - old) / (f.len() as f64 * dt);
            }
            None => {
                self.pos_m = self.raw_pos_m;
                self.vel_mps = self.raw_vel_mps;
            }
        }
    }
}

/// `(p, v)` after `dt` of deceleration at `a` towards standstill.
#[inline]
fn decelerate(p: f64, v0: f64, a: f64, dt: f64) -> (f64, f64) {
    let dv = a * dt;
    let v1 = if v0.abs() <= dv {
        0.0
    } else {
        v0 - dv * v0.signum()
    };
    (p + 0.5 * (v0 + v1) * dt, v1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 62.5e-6;

    #[test]
    fn linear_segment_reaches_target_after_one_period() {
        let mut d = Demand::new(0.6, 0, 5.0);
        d.set_target(0.61, 0.02, 1.0);
        for _ in 0..160 {
            d.advance(DT);
        }
        assert!((d.pos_m - 0.605).abs() < 1e-12);
        assert!((d.vel_mps - 0.5).abs() < 1e-12);
        for _ in 0..160 {
            d.advance(DT);
        }
        assert!((d.pos_m - 0.61).abs() < 1e-12);
        // No new setpoint: it coasts on, decelerating at 5 m/s².
        for _ in 0..16 {
            d.advance(DT);
        }
        assert!(
            (d.vel_mps - (0.5 - 5.0 * 16.0 * DT)).abs() < 1e-9,
            "{}",
            d.vel_mps
        );
        assert!(d.pos_m > 0.61);
        // A late setpoint restarts a segment from where the demand is.
        d.set_target(0.62, 0.02, 1.0);
        let v = (0.62 - d.pos_m) / 0.02;
        d.advance(DT);
        assert!((d.vel_mps - v).abs() < 1e-9);
    }

    #[test]
    fn coasting_stops_within_v_squared_over_2a() {
        let mut d = Demand::new(0.6, 0, 5.0);
        d.set_target(0.606, 0.02, 1.0);
        for _ in 0..2000 {
            d.advance(DT);
        }
        assert_eq!(d.vel_mps, 0.0);
        let overrun = d.pos_m - 0.606;
        assert!((overrun - 0.3 * 0.3 / 10.0).abs() < 1e-5, "{overrun}");
    }

    #[test]
    fn smoothing_is_monotone_c1_and_delays_half_a_window() {
        // A setpoint ramp at 0.1 m/s: the smoothed demand lags the raw one
        // by W/2 in steady state, its velocity is continuous, and it never
        // overshoots a final hold.
        let n = 320;
        let mut d = Demand::new(0.6, n, 5.0);
        let mut sp = 0.6;
        let mut prev_v: f64 = 0.0;
        let mut max_dv: f64 = 0.0;
        for _ in 0..10 {
            sp += 0.002;
            d.set_target(sp, 0.02, 1.0);
            for _ in 0..n {
                d.advance(DT);
                max_dv = max_dv.max((d.vel_mps - prev_v).abs());
                prev_v = d.vel_mps;
            }
        }
        // Raw demand is at sp; smoothed = sp − v·W/2 (the n samples of the
        // window average to a lag of (n − 1)/2 substeps).
        let lag_s = (n - 1) as f64 / 2.0 * DT;
        assert!((d.pos_m - (sp - 0.1 * lag_s)).abs() < 1e-9, "{}", d.pos_m);
        assert!((d.vel_mps - 0.1).abs() < 1e-9);
        // Velocity changes by at most v/n per substep (a ramp, no step).
        assert!(max_dv <= 0.1 / n as f64 + 1e-9, "{max_dv}");
        // Keep the last setpoint coming: the demand settles on it without
        // passing it.
        for _ in 0..3 {
            d.set_target(sp, 0.02, 1.0);
            for _ in 0..n {
                d.advance(DT);
                assert!(d.pos_m <= sp + 1e-12);
            }
        }
        assert!((d.pos_m - sp).abs() < 1e-12);
    }

    #[test]
    fn hold_resets_the_filter() {
        let mut d = Demand::new(0.6, 320, 5.0);
        d.set_target(0.62, 0.02, 1.0);
        for _ in 0..100 {
            d.advance(DT);
        }
        d.hold(0.7);
        d.advance(DT);
        assert!((d.pos_m - 0.7).abs() < 1e-12);
        assert_eq!(d.vel_mps, 0.0);
    }

    #[test]
    fn speed_limit_slows_the_segment() {
        let mut d = Demand::new(0.6, 0, 5.0);
        d.set_target(0.7, 0.02, 1.0);
        assert!(d.speed_limited);
        d.advance(DT);
        assert_eq!(d.vel_mps, 1.0);
    }

    #[test]
    fn ramp_stops_within_v_squared_over_2a() {
        let mut d = Demand::new(0.6, 320, 5.0);
        d.start_ramp(0.6, 0.3, 5.0);
        let mut t = 0.0_f64;
        while d.vel_mps != 0.0 {
            d.advance(DT);
            t += DT;
        }
        assert!((t - 0.06).abs() < 1e-4, "{t}");
        assert!((d.pos_m - (0.6 + 0.3 * 0.3 / 10.0)).abs() < 1e-6);
    }
}
