//! Constants derived once from `[servo]`: motor electrical parameters, ball
//! screw ratios, loop gains and fault thresholds (equations in
//! `docs/servo.md`, "Loop design").

use std::f64::consts::{PI, SQRT_2, TAU};

use hexacue_common::config::servo::ServoConfig;

/// Leg-length limits of one axis, m (joint to joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegLimits {
    /// Shortest allowed (software) leg length, m.
    pub min_m: f64,
    /// Longest allowed (software) leg length, m.
    pub max_m: f64,
}

/// Everything one axis needs, in SI units; motor side (rad, rad/s, N·m, A)
/// unless the name says `_m`/`_mps`/`_n` (leg side).
#[derive(Debug, Clone, PartialEq)]
pub struct DriveParams {
    /// Phase resistance, Ω.
    pub r_ohm: f64,
    /// d-axis inductance `τe·R`, H.
    pub ld_h: f64,
    /// q-axis inductance, H.
    pub lq_h: f64,
    /// Magnet flux linkage `K_t,rms / (1.5·√2·p)`, Wb.
    pub psi_wb: f64,
    /// Pole pairs.
    pub pole_pairs: f64,
    /// q-axis torque constant `1.5·p·ψ_f`, N·m/A.
    pub kt_nm_per_a: f64,
    /// Current limit (peak torque), A.
    pub i_max_a: f64,
    /// Continuous current (rated torque), A.
    pub i_rated_a: f64,
    /// Rotor + screw inertia, kg·m².
    pub shaft_inertia_kgm2: f64,
    /// Viscous friction, N·m·s/rad.
    pub viscous_nm_s: f64,
    /// Coulomb friction, N·m.
    pub coulomb_nm: f64,
    /// Speed limit of the demand, rad/s.
    pub max_speed_rad_s: f64,
    /// Screw ratio `2π / lead`, rad/m.
    pub k_rad_per_m: f64,
    /// Screw efficiency.
    pub efficiency: f64,
    /// `1/η − η`: the efficiency factor's change from driving to
    /// back-driving.
    pub back_drive_gain: f64,
    /// Reflected shaft inertia + rod mass at the leg, kg.
    pub axis_mass_kg: f64,
    /// Nominal load mass per leg used for the speed gains, kg.
    pub nominal_load_kg: f64,
    /// Current-loop period (physics substep), s.
    pub dt_s: f64,
    /// Speed-loop period in substeps.
    pub speed_div: u32,
    /// Position-loop period in substeps.
    pub position_div: u32,
    /// Current-loop open-loop crossover ω_o, rad/s.
    pub cur_crossover_rad_s: f64,
    /// Current PI: d-axis proportional gain `L_d·ω_o`, V/A.
    pub cur_kp_d: f64,
    /// q-axis proportional gain, V/A.
    pub cur_kp_q: f64,
    /// d-axis integral gain, V/(A·s).
    pub cur_ki_d: f64,
    /// q-axis integral gain, V/(A·s).
    pub cur_ki_q: f64,
    /// Back-calculation anti-windup factor per substep.
    pub cur_aw: f64,
    /// Speed PI proportional gain, A/(rad/s).
    pub spd_kp: f64,
    /// Speed PI integral gain, A/rad.
    pub spd_ki: f64,
    /// Position P gain, 1/s.
    pub pos_kp: f64,
    /// Velocity feed-forward gain.
    pub vel_ff: f64,
    /// Encoder quantum, rad.
    pub encoder_rad: f64,
    /// Software leg limits.
    pub limits: LegLimits,
    /// End-of-stroke switch positions (low, high), m.
    pub switch_m: (f64, f64),
    /// Hard-stop positions (low, high), m.
    pub stop_m: (f64, f64),
    /// Hard-stop stiffness, N/m, and damping, N·s/m.
    pub stop_k: f64,
    /// Hard-stop damping, N·s/m.
    pub stop_c: f64,
    /// Brake holding force at the leg, N.
    pub brake_force_n: f64,
    /// Brake stiffness, N/m.
    pub brake_k: f64,
    /// Brake damping, N·s/m.
    pub brake_c: f64,
    /// Hot-path constants (reciprocals, thresholds) precomputed from the
    /// fields above.
    pub hot: HotConstants,
    /// Configuration the axis was built from (thresholds, DC bus).
    pub cfg: ServoConfig,
}

/// Reciprocals and thresholds used every substep (so the substep does no
/// division by a constant and no config lookups).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HotConstants {
    /// `1/L_d`, 1/H.
    pub inv_ld: f64,
    /// `1/L_q`, 1/H.
    pub inv_lq: f64,
    /// `lead/2π`, m/rad.
    pub inv_k: f64,
    /// Counts per rad.
    pub counts_per_rad: f64,
    /// `1/(speed-loop period)`, 1/s.
    pub inv_speed_period: f64,
    /// Speed-loop period `dt·speed_div`, s.
    pub t_speed: f64,
    /// Position-loop period `dt·position_div`, s.
    pub t_position: f64,
    /// `1.5·dt/t_speed = 1.5/speed_div`: the mean inverter power of a
    /// speed-loop period from its substeps' `Σ (v_d·i_d + v_q·i_q)`.
    pub power_mean_scale: f64,
    /// `I_rated²·t_speed`, A²·s.
    pub i_rated_sq_t_speed: f64,
    /// I²t budget `(I_max² − I_rated²)·t_peak`, A²·s.
    pub i2t_budget: f64,
    /// `I_rated²`, A².
    pub i_rated_sq: f64,
    /// `overcurrent_a²`, A².
    pub overcurrent_sq: f64,
    /// Following-error limit, m.
    pub fe_limit_m: f64,
    /// Standstill speed, m/s.
    pub standstill_mps: f64,
    /// Quick-stop deceleration, m/s².
    pub quick_stop_decel: f64,
    /// Fault-ramp deceleration, m/s².
    pub fault_decel: f64,
    /// Undervoltage threshold, V.
    pub undervoltage_v: f64,
    /// Overvoltage threshold, V.
    pub overvoltage_v: f64,
    /// `1/R_supply` of the DC bus, 1/Ω.
    pub inv_supply_r: f64,
    /// `1/R_brake`, 1/Ω.
    pub inv_brake_r: f64,
    /// `1/C`, 1/F.
    pub inv_bus_c: f64,
    /// Chopper on threshold, V.
    pub chopper_on_v: f64,
    /// Chopper off threshold, V.
    pub chopper_off_v: f64,
    /// Motor step (trapezoidal, `h = dt/2`): `1 + h·R/L_d`, `1 + h·R/L_q`.
    pub m_c11: f64,
    /// `1 + h·R/L_q`.
    pub m_c22: f64,
    /// `1 − h·R/L_d`.
    pub m_e11: f64,
    /// `1 − h·R/L_q`.
    pub m_e22: f64,
    /// `L_q/L_d`.
    pub m_rqd: f64,
    /// `L_d/L_q`.
    pub m_rdq: f64,
    /// `dt/L_d`, s/H.
    pub m_dt_ld: f64,
    /// `dt/L_q`, s/H.
    pub m_dt_lq: f64,
    /// `dt/2`, s.
    pub half_dt: f64,
    /// Torque: `1.5·p·ψ_f`, N·m/A.
    pub torque_psi: f64,
    /// Torque: `1.5·p·(L_d − L_q)`, N·m/A².
    pub torque_rel: f64,
    /// Current PI: `K_i,d·dt`, `K_i,q·dt`, V/A.
    pub cur_ki_dt_d: f64,
    /// `K_i,q·dt`, V/A.
    pub cur_ki_dt_q: f64,
}

/// Effective current-loop delay: one period of computation delay plus half
/// a period of PWM zero-order hold.
pub const CURRENT_LOOP_DELAY_PERIODS: f64 = 1.5;

/// Open-loop crossover `ω_o` of the current loop that gives a closed-loop
/// −3 dB bandwidth `ω_b` once the delay `τ = 1.5·dt` is counted. With the
/// PI zero cancelling the `R/L` pole the loop is `ω_o·e^(−sτ)/s`, and
/// `|T(jω_b)|² = ½` gives `ω_o = ω_b·(√(1 + sin²φ) − sin φ)`, `φ = ω_b·τ`.
pub fn current_loop_crossover(wb: f64, dt: f64) -> f64 {
    let s = (wb * CURRENT_LOOP_DELAY_PERIODS * dt).sin();
    wb * ((1.0 + s * s).sqrt() - s)
}

impl DriveParams {
    /// Derive everything from a validated config, the axis' leg limits and
    /// the nominal load mass per leg (for the speed-loop gains).
    pub fn new(cfg: &ServoConfig, limits: LegLimits, nominal_load_kg: f64) -> Self {
        let m = &cfg.motor;
        let s = &cfg.screw;
        let c = &cfg.control;
        let p = f64::from(m.pole_pairs);
        let ld = m.electrical_time_constant_s * m.phase_resistance_ohm;
        let lq = ld * m.saliency_lq_over_ld;
        let kt = m.torque_constant_nm_per_arms / SQRT_2;
        let k = TAU / s.lead_m;
        let shaft = m.rotor_inertia_kgm2 + s.screw_inertia_kgm2;
        let axis_mass = shaft * k * k + s.moving_mass_kg;
        let dt = 1.0 / c.current_loop_hz;
        let wc = current_loop_crossover(TAU * c.current_bandwidth_hz, dt);
        let ws = TAU * c.speed_bandwidth_hz;
        // Motor-side inertia the speed loop sees at the nominal load.
        let j_total = shaft + (s.moving_mass_kg + nominal_load_kg) / (k * k);
        let spd_kp = j_total * ws / kt;
        let ratio = |a: f64, b: f64| (a / b).round().max(1.0) as u32;
        let speed_div = ratio(c.current_loop_hz, c.speed_loop_hz);
        let position_div = ratio(c.current_loop_hz, c.position_loop_hz);
        let over = |d: f64| (limits.min_m - d, limits.max_m + d);
        let stop_m = over(s.hard_stop_overtravel_m);
        let brake_k = s.brake_stiffness_n_per_m;
        let f = &cfg.faults;
        let inv = &cfg.inverter;
        let i_max = m.peak_torque_nm / kt;
        let i_rated = m.rated_torque_nm / kt;
        let hot = HotConstants {
            inv_ld: 1.0 / ld,
            inv_lq: 1.0 / lq,
            inv_k: 1.0 / k,
            counts_per_rad: 2f64.powi(c.encoder_bits as i32) / TAU,
            inv_speed_period: 1.0 / (dt * f64::from(speed_div)),
            t_speed: dt * f64::from(speed_div),
            t_position: dt * f64::from(position_div),
            power_mean_scale: 1.5 / f64::from(speed_div),
            i_rated_sq_t_speed: i_rated * i_rated * (dt * f64::from(speed_div)),
            i2t_budget: (i_max * i_max - i_rated * i_rated) * f.i2t_peak_time_s,
            i_rated_sq: i_rated * i_rated,
            overcurrent_sq: f.overcurrent_a * f.overcurrent_a,
            fe_limit_m: f.following_error_limit_m,
            standstill_mps: f.standstill_speed_mps,
            quick_stop_decel: f.quick_stop_decel_mps2,
            fault_decel: f.fault_decel_mps2,
            undervoltage_v: inv.undervoltage_v,
            overvoltage_v: inv.overvoltage_v,
            inv_supply_r: 1.0 / inv.supply_resistance_ohm,
            inv_brake_r: 1.0 / inv.braking_resistor_ohm,
            inv_bus_c: 1.0 / inv.dc_bus_capacitance_f,
            chopper_on_v: inv.chopper_on_v,
            chopper_off_v: inv.chopper_off_v,
            m_c11: 1.0 + 0.5 * dt * m.phase_resistance_ohm / ld,
            m_c22: 1.0 + 0.5 * dt * m.phase_resistance_ohm / lq,
            m_e11: 1.0 - 0.5 * dt * m.phase_resistance_ohm / ld,
            m_e22: 1.0 - 0.5 * dt * m.phase_resistance_ohm / lq,
            m_rqd: lq / ld,
            m_rdq: ld / lq,
            m_dt_ld: dt / ld,
            m_dt_lq: dt / lq,
            half_dt: 0.5 * dt,
            torque_psi: kt,
            torque_rel: 1.5 * p * (ld - lq),
            cur_ki_dt_d: m.phase_resistance_ohm * wc * dt,
            cur_ki_dt_q: m.phase_resistance_ohm * wc * dt,
        };
        DriveParams {
            r_ohm: m.phase_resistance_ohm,
            ld_h: ld,
            lq_h: lq,
            psi_wb: kt / (1.5 * p),
            pole_pairs: p,
            kt_nm_per_a: kt,
            i_max_a: i_max,
            i_rated_a: i_rated,
            shaft_inertia_kgm2: shaft,
            viscous_nm_s: m.viscous_friction_nm_s_per_rad,
            coulomb_nm: m.coulomb_friction_nm,
            max_speed_rad_s: m.max_speed_rpm * PI / 30.0,
            k_rad_per_m: k,
            efficiency: s.efficiency,
            back_drive_gain: 1.0 / s.efficiency - s.efficiency,
            axis_mass_kg: axis_mass,
            nominal_load_kg,
            dt_s: dt,
            speed_div,
            position_div,
            cur_crossover_rad_s: wc,
            cur_kp_d: ld * wc,
            cur_kp_q: lq * wc,
            cur_ki_d: m.phase_resistance_ohm * wc,
            cur_ki_q: m.phase_resistance_ohm * wc,
            // Tracking time constant 1/ω_c.
            cur_aw: (wc * dt).min(1.0),
            spd_kp,
            spd_ki: spd_kp * ws / c.speed_pi_zero_ratio,
            pos_kp: TAU * c.position_bandwidth_hz,
            vel_ff: c.velocity_feedforward,
            encoder_rad: TAU / 2f64.powi(c.encoder_bits as i32),
            limits,
            switch_m: over(s.limit_switch_overtravel_m),
            stop_m,
            stop_k: s.hard_stop_stiffness_n_per_m,
            stop_c: s.hard_stop_damping_n_s_per_m,
            brake_force_n: s.brake_holding_torque_nm * k,
            brake_k,
            // ζ ≈ 0.5 on the axis mass.
            brake_c: (brake_k * axis_mass).sqrt(),
            hot,
            cfg: cfg.clone(),
        }
    }

    /// Leg speed at motor speed `w` rad/s.
    #[inline]
    pub fn leg_speed_mps(&self, w_rad_s: f64) -> f64 {
        w_rad_s * self.hot.inv_k
    }

    /// Largest dq voltage vector the inverter can apply at bus voltage `v`
    /// (space-vector modulation, linear range): `v / √3`.
    #[inline]
    pub fn voltage_limit_v(v_bus: f64) -> f64 {
        v_bus * (1.0 / 3f64.sqrt())
    }

    /// Motor speed (rad/s) above which the inverter cannot hold `iq_a` with
    /// `i_d = 0` at bus voltage `v_bus` (steady state): the base speed for
    /// that current.
    pub fn base_speed_rad_s(&self, iq_a: f64, v_bus: f64) -> f64 {
        // |v|² = (R·i + ke·ω)² + (p·Lq·i·ω)² = V², ke = p·ψ.
        let v = Self::voltage_limit_v(v_bus);
        let ke = self.pole_pairs * self.psi_wb;
        let x = self.pole_pairs * self.lq_h * iq_a;
        let ri = self.r_ohm * iq_a;
        let a = ke * ke + x * x;
        let b = 2.0 * ri * ke;
        let c = ri * ri - v * v;
        (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DriveParams {
        let limits = LegLimits {
            min_m: 0.56,
            max_m: 0.78,
        };
        DriveParams::new(&ServoConfig::default(), limits, 40.0)
    }

    #[test]
    fn derived_motor_constants_are_consistent() {
        let p = params();
        // T = 1.5·p·ψ·iq must give the data-sheet torque per A rms at
        // iq = √2·I_rms.
        let t = 1.5 * p.pole_pairs * p.psi_wb * SQRT_2;
        assert!((t - 0.544).abs() < 1e-12);
        assert!((p.ld_h / p.r_ohm - 8.5e-3).abs() < 1e-15);
        // Back-EMF line-line rms per krpm: √3/√2·p·ψ·(1000·π/30).
        let ke = 3f64.sqrt() / SQRT_2 * p.pole_pairs * p.psi_wb * 1000.0 * PI / 30.0;
        assert!((ke - 0.544 / 3f64.sqrt() * 1000.0 * PI / 30.0).abs() < 1e-9);
    }

    #[test]
    fn base_speed_brackets_the_rating() {
        let p = params();
        let rpm = |w: f64| w * 30.0 / PI;
        // Peak torque is available up to about the rated speed, rated torque
        // up to about the maximum speed: a consistent torque–speed curve.
        let at_peak = rpm(p.base_speed_rad_s(p.i_max_a, 325.0));
        let at_rated = rpm(p.base_speed_rad_s(p.i_rated_a, 325.0));
        assert!((2900.0..3500.0).contains(&at_peak), "{at_peak}");
        assert!((5500.0..6500.0).contains(&at_rated), "{at_rated}");
    }
}
