//! Motion at the rider's head: attitude, body angular velocity and
//! acceleration from the state and its derivative, then the specific force
//! f = a − g resolved in the configured output frame.
//!
//! Computed once per frame. The heading never needs a rotation: with
//! R = Rz(ψ)·Ry(θ)·Rx(φ), f_world = Rz(ψ)·(a_O,heading + g·ẑ + Ry(θ)·Rx(φ)·a_rel),
//! so the road frame Rz·Ry sees Ry(θ)ᵀ·(a_O,heading + g·ẑ) + Rx(φ)·a_rel and the
//! body frame Rx(φ)ᵀ of that. The pitch's sine and cosine are the grade's
//! (θ = −atan Γ ⇒ cos θ = cos γ, sin θ = −sin γ), so only φ needs a sin_cos.

use hexacue_common::config::dynamics::OutputFrame;
use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::wire::VehicleMotion;
use nalgebra::Vector3;

use crate::model::{ix, Eval, Params, Vector};

/// Everything about the bicycle's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Pitch θ = −atan(chord slope), rad (nose up negative).
    pub pitch_rad: f64,
    /// Pitch rate θ̇, rad/s.
    pub pitch_rate_rad_s: f64,
    /// Height of the reference point, m.
    pub bounce_m: f64,
    /// Effective lateral velocity, m/s.
    pub lateral_velocity_mps: f64,
    /// Effective yaw rate, rad/s.
    pub yaw_rate_rad_s: f64,
    /// Body angular velocity (p, q, r) in the body frame, rad/s.
    pub omega_body: Vector3<f64>,
    /// Reference-point acceleration plus g·ẑ in the heading frame Rz(ψ), m/s².
    pub f_heading: Vector3<f64>,
    /// Head acceleration relative to the reference point, body frame:
    /// ω̇ × d + ω × (ω × d), m/s².
    pub a_rel_body: Vector3<f64>,
    /// (sin φ, cos φ) of the lean.
    pub lean_sin_cos: (f64, f64),
    /// (sin θ, cos θ) of the pitch.
    pub pitch_sin_cos: (f64, f64),
}

/// Pitch, pitch rate and pitch acceleration from the road under the bicycle.
fn pitch_terms(e: &Eval, s_dot: f64, s_ddot: f64) -> (f64, f64, f64) {
    let c = &e.contact;
    let one = 1.0 + c.slope * c.slope;
    let g_dot = c.dslope * s_dot;
    let g_ddot = c.ddslope * s_dot * s_dot + c.dslope * s_ddot;
    // θ = −atan Γ  (uphill: Γ > 0 → nose up → θ < 0, ISO 8855).
    let theta = if c.slope == 0.0 { 0.0 } else { -c.slope.atan() };
    let theta_dot = -g_dot / one;
    let theta_ddot = -g_ddot / one + 2.0 * c.slope * g_dot * g_dot / (one * one);
    (theta, theta_dot, theta_ddot)
}

/// Compute the head motion at state `x`, whose derivative is `e`, under `c`.
pub fn kinematics(p: &Params, x: &Vector, e: &Eval) -> Kinematics {
    let dx = &e.dx;
    let (phi, phi_dot, phi_ddot) = (x[ix::PHI], x[ix::PHI_DOT], dx[ix::PHI_DOT]);

    // s̈ = d(u·cos γ)/dt, with cos γ = (1 + Γ²)^(−1/2).
    let u = x[ix::U].max(0.0);
    let s_dot = e.u_h;
    let slope = e.contact.slope;
    let slope_dot = e.contact.dslope * s_dot;
    let s_ddot = dx[ix::U] * e.cos_g - u * slope * slope_dot * e.cos_g.powi(3);
    let (theta, theta_dot, theta_ddot) = pitch_terms(e, s_dot, s_ddot);

    let psi_dot = x[ix::R];
    let psi_ddot = dx[ix::R];
    let v = x[ix::V];
    let v_dot = dx[ix::V];

    // Reference-point acceleration in the heading frame, plus gravity's reaction.
    let z_ddot = e.contact.ddz * s_dot * s_dot + e.contact.dz * s_ddot;
    let f_heading = Vector3::new(
        s_ddot - v * psi_dot,
        v_dot + s_dot * psi_dot,
        z_ddot + GRAVITY_MPS2,
    );

    // Body angular velocity and acceleration from the Z-Y-X Euler rates.
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = (-e.sin_g, e.cos_g);
    let omega = Vector3::new(
        phi_dot - psi_dot * st,
        theta_dot * cf + psi_dot * sf * ct,
        -theta_dot * sf + psi_dot * cf * ct,
    );
    let omega_dot = Vector3::new(
        phi_ddot - psi_ddot * st - psi_dot * theta_dot * ct,
        theta_ddot * cf - theta_dot * phi_dot * sf
            + psi_ddot * sf * ct
            + psi_dot * phi_dot * cf * ct
            - psi_dot * theta_dot * sf * st,
        -theta_ddot * sf - theta_dot * phi_dot * cf + psi_ddot * cf * ct
            - psi_dot * phi_dot * sf * ct
            - psi_dot * theta_dot * cf * st,
    );

    // Head relative to the reference point below the centre of mass, body
    // frame. The bicycle leans about its contact line, which lies h·sin φ to
    // the side of the reference point, so the offset d_eff = d + Rx(φ)ᵀ·
    // (0, h·sin φ, 0) moves in the body with the lean:
    // a_rel = d̈ + 2ω × ḋ + ω̇ × d_eff + ω × (ω × d_eff).
    let h = p.cg_h;
    let (s2, c2) = (2.0 * sf * cf, cf * cf - sf * sf);
    let d = p.head + Vector3::new(0.0, h * sf * cf, -h * sf * sf);
    let d_phi = Vector3::new(0.0, h * c2, -h * s2);
    let d_dot = d_phi * phi_dot;
    let d_ddot =
        d_phi * phi_ddot + Vector3::new(0.0, -2.0 * h * s2, -2.0 * h * c2) * (phi_dot * phi_dot);
    let a_rel_body =
        d_ddot + 2.0 * omega.cross(&d_dot) + omega_dot.cross(&d) + omega.cross(&omega.cross(&d));
    Kinematics {
        pitch_rad: theta + 0.0,
        pitch_rate_rad_s: theta_dot + 0.0,
        bounce_m: e.contact.z,
        lateral_velocity_mps: v,
        yaw_rate_rad_s: psi_dot,
        omega_body: omega,
        f_heading,
        a_rel_body,
        lean_sin_cos: (sf, cf),
        pitch_sin_cos: (st, ct),
    }
}

/// Rx(φ)·v.
fn rot_x((s, c): (f64, f64), v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z)
}

/// Rx(φ)ᵀ·v.
fn rot_x_t((s, c): (f64, f64), v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, c * v.y + s * v.z, c * v.z - s * v.y)
}

/// Ry(θ)ᵀ·v.
fn rot_y_t((s, c): (f64, f64), v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(c * v.x - s * v.z, v.y, s * v.x + c * v.z)
}

/// Specific force at the reference point (no head terms), road frame
/// Rz(ψ)·Ry(θ): the tyres' and the air's force over the mass, m/s².
pub fn reference_force(k: &Kinematics) -> [f64; 3] {
    let f = rot_y_t(k.pitch_sin_cos, &k.f_heading);
    [f.x, f.y, f.z]
}

/// Assemble the wire message.
pub fn motion(x: &Vector, k: &Kinematics, frame: OutputFrame) -> VehicleMotion {
    let lean = k.lean_sin_cos;
    let f_road_level = rot_y_t(k.pitch_sin_cos, &k.f_heading);
    let (f, w) = match frame {
        // Body → road is Rx(φ): ω_road = Rx(φ)·ω_body.
        OutputFrame::Road => (
            f_road_level + rot_x(lean, &k.a_rel_body),
            rot_x(lean, &k.omega_body),
        ),
        OutputFrame::Body => (rot_x_t(lean, &f_road_level) + k.a_rel_body, k.omega_body),
    };
    VehicleMotion {
        specific_force_mps2: [f.x, f.y, f.z],
        angular_velocity_rad_s: [w.x, w.y, w.z],
        position_m: [x[ix::X], x[ix::Y], k.bounce_m],
        attitude_rad: [x[ix::PHI], k.pitch_rad, x[ix::PSI]],
        speed_mps: x[ix::U].max(0.0),
    }
}
