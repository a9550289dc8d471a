//! Game nonsense replayed through the telemetry guard: each case is detected
//! (flag and counter), brings the motion to rest or holds it, and resumes
//! without a step when real driving resumes. Every case runs twice: with
//! the default slew limit (the output never steps more than the configured
//! `force_rate_max_mps3`·dt) and with the slew limit out of the way (the
//! hold, decay and blend ramps alone keep every step under 0.5 m/s² per
//! frame, i.e. 25 m/s³, for a 3 m/s² cue).

use crate::common;

use common::{Car, FRAME_NS};
use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::wire::VehicleMotion;
use hexacue_input::source::{
    Anomaly, GuardConfig, OutSimPacket, RejectReason, SourceCounters, SourceFlags, TelemetryGuard,
};

/// Packets per frame at 100 Hz.
const PER_FRAME: u32 = 2;
const ACCEL: f64 = 3.0;

struct Run {
    guard: TelemetryGuard,
    counters: SourceCounters,
    now_ns: u64,
    out: Vec<(VehicleMotion, u32)>,
}

impl Run {
    fn new(cfg: GuardConfig) -> Self {
        Run {
            guard: TelemetryGuard::new(cfg),
            counters: SourceCounters::default(),
            now_ns: 1_000_000_000,
            out: Vec::new(),
        }
    }

    /// One frame with these packets.
    fn frame(&mut self, packets: &[OutSimPacket]) {
        for p in packets {
            self.guard
                .offer(&p.to_sample(), self.now_ns, &mut self.counters);
        }
        self.now_ns += FRAME_NS;
        let r = self.guard.frame(self.now_ns, &mut self.counters);
        self.out.push(r);
    }

    /// `frames` frames of `car` from game time `*t_ms` (advanced).
    fn drive(&mut self, car: &Car, t_ms: &mut u32, frames: usize) {
        for _ in 0..frames {
            let ps: Vec<_> = (0..PER_FRAME)
                .map(|i| car.packet(*t_ms + 10 * (i + 1)))
                .collect();
            *t_ms += 10 * PER_FRAME;
            self.frame(&ps);
        }
    }

    fn last(&self) -> (VehicleMotion, u32) {
        *self.out.last().expect("frames")
    }

    fn flags_seen(&self, from: usize) -> u32 {
        self.out[from..].iter().fold(0, |a, (_, f)| a | f)
    }

    /// Largest per-frame change of any specific-force or angular-velocity
    /// component.
    fn max_step(&self) -> (f64, f64) {
        let mut df: f64 = 0.0;
        let mut dw: f64 = 0.0;
        for w in self.out.windows(2) {
            for k in 0..3 {
                df = df.max((w[1].0.specific_force_mps2[k] - w[0].0.specific_force_mps2[k]).abs());
                dw = dw.max(
                    (w[1].0.angular_velocity_rad_s[k] - w[0].0.angular_velocity_rad_s[k]).abs(),
                );
            }
        }
        (df, dw)
    }
}

fn at_rest(m: &VehicleMotion) -> bool {
    let f = m.specific_force_mps2;
    f[0].abs() < 1e-6
        && f[1].abs() < 1e-6
        && (f[2] - GRAVITY_MPS2).abs() < 1e-6
        && m.angular_velocity_rad_s.iter().all(|w| w.abs() < 1e-9)
}

fn live_fx(m: &VehicleMotion) -> bool {
    (m.specific_force_mps2[0] - ACCEL).abs() < 1e-3
}

/// Run `case` with both slew settings and check the step bounds.
fn both(case: impl Fn(&mut Run)) {
    let default = GuardConfig::default();
    let mut r = Run::new(default);
    case(&mut r);
    let (df, dw) = r.max_step();
    let dt = FRAME_NS as f64 * 1e-9;
    assert!(
        df <= default.force_rate_max_mps3 * dt + 1e-9,
        "force step {df} beyond the slew limit"
    );
    assert!(dw <= default.angular_accel_max_rad_s2 * dt + 1e-9);

    let loose = GuardConfig {
        force_rate_max_mps3: 1e5,
        angular_accel_max_rad_s2: 1e4,
        ..default
    };
    let mut r = Run::new(loose);
    case(&mut r);
    let (df, _) = r.max_step();
    assert!(df < 0.5, "the ramps alone step {df} m/s² in one frame");
}

/// Start: 1 s of driving, live.
fn start(r: &mut Run, car: &Car, t: &mut u32) {
    r.drive(car, t, 50);
    let (m, f) = r.last();
    assert!(live_fx(&m), "{m:?}");
    assert_eq!(f, 0, "live driving has no flags");
}

#[test]
fn sender_stops_holds_then_decays_to_rest_then_blends_back() {
    both(|r| {
        let car = Car::new(0.4, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        let n = r.out.len();
        // Silence for 3 s.
        for _ in 0..150 {
            r.frame(&[]);
        }
        assert!(r.out[n].1 & SourceFlags::HOLDING != 0, "held first");
        assert!(live_fx(&r.out[n].0), "held value");
        assert!(r.last().1 & SourceFlags::STALE != 0);
        assert!(at_rest(&r.last().0), "{:?}", r.last().0);
        assert_eq!(r.counters.anomaly(Anomaly::Timeout), 1);
        // The game comes back with the time running on: a gap > max_gap_s
        // is a discontinuity, then the motion blends back in.
        t += 3_000;
        let n = r.out.len();
        r.drive(&car, &mut t, 60);
        assert_eq!(r.counters.anomaly(Anomaly::TimeJump), 1);
        assert!(r.flags_seen(n) & SourceFlags::BLENDING != 0);
        assert!(r.flags_seen(n) & SourceFlags::RESYNC != 0);
        assert!(live_fx(&r.last().0));
    });
}

#[test]
fn frozen_repeating_packets_hold_then_rest_and_resume() {
    both(|r| {
        let car = Car::new(-1.0, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        // Paused: the last packet over and over (same time, same content),
        // then the same content with the time running on.
        let frozen = car.packet(t);
        for _ in 0..50 {
            r.frame(&[frozen, frozen]);
        }
        let mut moving_time = frozen;
        for _ in 0..50 {
            moving_time.time_ms += 20;
            r.frame(&[moving_time]);
        }
        assert!(r.counters.anomaly(Anomaly::Frozen) >= 150);
        assert!(at_rest(&r.last().0));
        assert!(r.last().1 & SourceFlags::STALE != 0);
        // Unpaused: time and motion continue from the frozen packet.
        let resumed = Car {
            t0_ms: moving_time.time_ms,
            v0_mps: car.v0_mps + ACCEL * f64::from(t - car.t0_ms) * 1e-3,
            p0_m: [
                f64::from(frozen.pos[0]) / 65536.0,
                f64::from(frozen.pos[1]) / 65536.0,
            ],
            ..car
        };
        let mut t2 = resumed.t0_ms;
        let n = r.out.len();
        r.drive(&resumed, &mut t2, 60);
        assert!(r.flags_seen(n) & SourceFlags::BLENDING != 0);
        assert!(live_fx(&r.last().0));
    });
}

#[test]
fn time_stopped_with_changing_content_is_ignored() {
    both(|r| {
        let car = Car::new(0.0, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        let mut p = car.packet(t);
        for i in 0..100 {
            p.accel[1] = 50.0 * ((i % 2) as f32); // nonsense at a stopped clock
            r.frame(&[p]);
        }
        assert!(r.counters.anomaly(Anomaly::TimeStopped) >= 99);
        assert!(at_rest(&r.last().0), "stopped time never drives the output");
    });
}

#[test]
fn time_backwards_replay_resyncs_and_blends() {
    both(|r| {
        let car = Car::new(2.0, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        // A replay rewinds 0.8 s: time and position go back.
        let mut t_back = t - 800;
        let n = r.out.len();
        r.drive(&car, &mut t_back, 60);
        assert!(r.counters.anomaly(Anomaly::TimeBackwards) >= 1);
        let seen = r.flags_seen(n);
        assert!(seen & SourceFlags::RESYNC != 0 && seen & SourceFlags::BLENDING != 0);
        assert!(live_fx(&r.last().0));
    });
}

#[test]
fn all_zero_packets_rest_then_resume() {
    both(|r| {
        let car = Car::new(0.3, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        let zero = OutSimPacket::default();
        for i in 0..100 {
            r.frame(&[OutSimPacket { time_ms: i, ..zero }]);
        }
        assert!(r.counters.anomaly(Anomaly::AllZero) >= 100);
        assert!(at_rest(&r.last().0));
        let n = r.out.len();
        r.drive(&car, &mut t, 60);
        assert!(r.flags_seen(n) & SourceFlags::BLENDING != 0);
        assert!(live_fx(&r.last().0));
    });
}

#[test]
fn teleport_to_the_pits_rests_and_resumes_at_standstill() {
    both(|r| {
        let car = Car::new(1.2, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        // Reset to the pits: 300 m away, standing still (identical packets,
        // so after the teleport they are frozen too: the motion decays to
        // rest on the timeout).
        let pits = Car {
            accel_mps2: 0.0,
            v0_mps: 0.0,
            p0_m: [-150.0, 400.0],
            t0_ms: t,
            ..car
        };
        let n = r.out.len();
        r.drive(&pits, &mut t, 80);
        assert!(r.counters.anomaly(Anomaly::Teleport) >= 1);
        assert!(r.flags_seen(n) & SourceFlags::RESYNC != 0);
        assert!(at_rest(&r.last().0), "{:?}", r.last().0);
        assert!(
            (r.last().0.position_m[1] - 150.0).abs() < 1e-3,
            "pose follows"
        );
    });
}

#[test]
fn velocity_jump_is_a_discontinuity() {
    both(|r| {
        let car = Car::new(0.0, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        // Same place, velocity suddenly 60 m/s higher (a game's reset).
        let mut p = car.packet(t + 10);
        p.vel[1] += 60.0;
        r.frame(&[p]);
        assert_eq!(r.counters.anomaly(Anomaly::VelocityJump), 1);
        assert!(r.last().1 & SourceFlags::RESYNC != 0);
        r.drive(&car, &mut t, 60);
        assert!(live_fx(&r.last().0));
    });
}

#[test]
fn absurd_values_are_rejected_and_change_nothing() {
    both(|r| {
        let car = Car::new(0.0, ACCEL);
        let mut t = car.t0_ms;
        start(r, &car, &mut t);
        let before = r.last().0;
        let accepted = r.counters.accepted;
        let mut crash = car.packet(t + 10);
        crash.accel = [0.0, 5000.0, 0.0];
        let mut spin = car.packet(t + 10);
        spin.ang_vel = [0.0, 0.0, 300.0];
        let mut fast = car.packet(t + 10);
        fast.vel = [0.0, 3000.0, 0.0];
        let mut angle = car.packet(t + 10);
        angle.heading = 1e6;
        // Only nonsense this frame: the output holds.
        r.frame(&[crash, spin, fast, angle]);
        assert_eq!(r.counters.rejected(RejectReason::OutOfRange), 4);
        assert_eq!(r.counters.accepted, accepted);
        assert_eq!(r.last().0.specific_force_mps2, before.specific_force_mps2);
        r.drive(&car, &mut t, 10);
        assert!(live_fx(&r.last().0));
    });
}
