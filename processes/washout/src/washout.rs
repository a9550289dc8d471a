//! [`Washout`]: the classical washout of §4 with the fuzzy tuner of §5.

use hexacue_common::config::plausibility::PlausibilityConfig;
use hexacue_common::config::washout::{WashoutConfig, WashoutMode};
use hexacue_common::constants::GRAVITY_MPS2;
use hexacue_common::plausibility::saturate;
use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;
use nalgebra::Vector3;

use crate::euler::EulerTrig;
use crate::filters::{Lowpass1, Lowpass2, RateHighpass, TranslationalAxis};
use crate::fuzzy::{input, out, FuzzyEngine, N_INPUTS, N_OUTPUTS};
use crate::margins::Margins;
use crate::workspace::{WorkspaceReport, WorkspaceStage};
use crate::WashoutError;

mod mpc_mode;

/// Fuzzy inputs and the parameters in use this frame (in fixed mode the
/// fixed values; the inputs are computed in both modes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tuning {
    /// Normalised translational margins DL `[x, y, z]` (1 = as far from the
    /// limit as at neutral, 0 = at the limit), of the pose commanded in the
    /// previous frame.
    pub dl: [f64; 3],
    /// Normalised angular margins AL `[roll, pitch, yaw]`.
    pub al: [f64; 3],
    /// Low-frequency specific-force magnitude LFSF `[x, y, z]`, m/s²
    /// (first-order low-pass of the unscaled specific force minus gravity;
    /// the tilt-rate rules use `√(lfsf_x² + lfsf_y²)`).
    pub lfsf: [f64; 3],
    /// Translational high-pass cutoff ω_HPFD `[x, y, z]`, rad/s.
    pub w_hpf_d_rad_s: [f64; 3],
    /// Tilt low-pass cutoff ω_LPFD `[x, y]`, rad/s.
    pub w_lpf_d_rad_s: [f64; 2],
    /// Rotational high-pass cutoff ω_HPFθ `[roll, pitch, yaw]`, rad/s.
    pub w_hpf_theta_rad_s: [f64; 3],
    /// Specific-force scale K `[x, y, z]`.
    pub k: [f64; 3],
    /// Tilt-rate limit on roll and pitch, rad/s.
    pub tilt_rate_limit_rad_s: f64,
}

impl Tuning {
    /// The tuning record of margins `m` (`[DL x y z, AL roll pitch yaw]`),
    /// LFSF `lfsf` and the parameters `p` of a frame.
    fn of(m: &[f64; 6], lfsf: [f64; 3], p: &Fixed) -> Tuning {
        Tuning {
            dl: [m[0], m[1], m[2]],
            al: [m[3], m[4], m[5]],
            lfsf,
            w_hpf_d_rad_s: p.w_hpf_d,
            w_lpf_d_rad_s: p.w_lpf_d,
            w_hpf_theta_rad_s: p.w_hpf_theta,
            k: p.k,
            tilt_rate_limit_rad_s: p.tilt_rate,
        }
    }
}

/// One frame of washout output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WashoutOutput {
    /// Commanded platform pose (after the workspace stage).
    pub pose: Pose,
    /// Specific force the rider feels on the platform, platform frame,
    /// m/s²: `Rᵀ·(a_platform − g_world)` with `g_world = (0, 0, −g)`.
    pub platform_specific_force_mps2: [f64; 3],
    /// Fuzzy inputs and parameters of this frame.
    pub tuning: Tuning,
    /// What the workspace stage did.
    pub workspace: WorkspaceReport,
}

/// Parameters of the fixed mode, in engine units.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fixed {
    w_hpf_d: [f64; 3],
    w_lpf_d: [f64; 2],
    w_hpf_theta: [f64; 3],
    k: [f64; 3],
    tilt_rate: f64,
}

/// Classical washout with fuzzy real-time tuning. `step` does not allocate.
#[derive(Debug, Clone)]
pub struct Washout {
    mode: WashoutMode,
    dt: f64,
    fixed: Fixed,
    zeta_t: [f64; 3],
    /// `Some(ω_b)` per axis for order 3.
    return_omega: [Option<f64>; 3],
    zeta_l: [f64; 2],
    max_sin_tilt: f64,
    rot_scale: [f64; 3],
    lfsf_omega: [f64; 3],
    engine: FuzzyEngine,
    margins: Margins,
    // State.
    /// Normalised margins of `pose` (when `margins_due` is false).
    pose_margins: [f64; 6],
    /// `pose_margins` not computed yet for `pose` ([`Washout::prepare_next`]).
    margins_due: bool,
    /// Sines and cosines of `pose`'s angles (from the step that made it).
    pose_trig: EulerTrig,
    trans: [TranslationalAxis; 3],
    tilt_lpf: [Lowpass2; 2],
    /// `[roll, pitch]` tilt after the rate limit, rad.
    tilt: [f64; 2],
    rot: [RateHighpass; 3],
    lfsf_lpf: [Lowpass1; 3],
    /// The filters' pose (before the workspace stage); its margins tune.
    pose: Pose,
    /// What the input is saturated to.
    bounds: PlausibilityConfig,
    workspace: WorkspaceStage,
    /// Commanded translations of the last two frames, for the felt force
    /// ([`Washout::felt_force`]).
    commanded: [[f64; 3]; 2],
    /// Commanded poses of the last two frames (every mode), for the
    /// velocity a switch to the model-predictive mode starts from.
    history: [[f64; 6]; 2],
    /// The model-predictive controller (`mode = "mpc"` only).
    mpc: Option<Box<crate::mpc::Mpc>>,
}

/// What the classical filters made of one frame's input.
#[derive(Debug, Clone, Copy)]
struct Filtered {
    /// Saturated specific force minus `(0, 0, g)`, m/s².
    f: [f64; 3],
    /// Saturated angular rate, rad/s.
    w: [f64; 3],
    /// Normalised margins of the last pose.
    m: [f64; 6],
    lfsf: [f64; 3],
    p: Fixed,
}

impl Washout {
    /// Build from a config (validated here), the platform whose margins
    /// tune the filters, and the frame period (normally
    /// [`FRAME_PERIOD_S`](hexacue_common::constants::FRAME_PERIOD_S)).
    pub fn new(
        cfg: &WashoutConfig,
        platform: StewartPlatform,
        dt_s: f64,
    ) -> Result<Self, WashoutError> {
        cfg.validate()?;
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 0.1) {
            return Err(WashoutError::FramePeriod { dt_s });
        }
        let t = &cfg.translational;
        let fixed = Fixed {
            w_hpf_d: t.omega_rad_s,
            w_lpf_d: cfg.tilt.omega_rad_s,
            w_hpf_theta: cfg.rotational.omega_rad_s,
            k: t.scale,
            tilt_rate: cfg.tilt.rate_limit_deg_s.to_radians(),
        };
        let mut fixed_out = [0.0; N_OUTPUTS];
        fixed_out[out::W_HPF_D..out::W_HPF_D + 3].copy_from_slice(&fixed.w_hpf_d);
        fixed_out[out::W_LPF_D..out::W_LPF_D + 2].copy_from_slice(&fixed.w_lpf_d);
        fixed_out[out::W_HPF_THETA..out::W_HPF_THETA + 3].copy_from_slice(&fixed.w_hpf_theta);
        fixed_out[out::K..out::K + 3].copy_from_slice(&fixed.k);
        fixed_out[out::TILT_RATE] = fixed.tilt_rate;
        let engine = FuzzyEngine::new(&cfg.fuzzy, &fixed_out)?;
        let order3 = t.order == 3;
        let margins = Margins::new(&platform);
        let workspace = WorkspaceStage::new(&cfg.workspace, platform.clone(), dt_s);
        let mpc = (cfg.mode == WashoutMode::Mpc).then(|| {
            Box::new(crate::mpc::Mpc::new(
                &cfg.mpc,
                platform,
                dt_s,
                workspace.plan_limits(cfg.mpc.limit_fraction),
            ))
        });
        Ok(Washout {
            mode: cfg.mode,
            dt: dt_s,
            fixed,
            zeta_t: t.zeta,
            return_omega: t.return_omega_rad_s.map(|w| order3.then_some(w)),
            zeta_l: cfg.tilt.zeta,
            max_sin_tilt: cfg.tilt.max_tilt_deg.to_radians().sin(),
            rot_scale: cfg.rotational.scale,
            lfsf_omega: cfg.fuzzy.lfsf_omega_rad_s,
            engine,
            pose_margins: margins.normalised_and_rotation(&Pose::NEUTRAL).0,
            margins_due: false,
            pose_trig: EulerTrig::of(&Pose::NEUTRAL),
            margins,
            trans: Default::default(),
            tilt_lpf: Default::default(),
            tilt: [0.0; 2],
            rot: Default::default(),
            lfsf_lpf: Default::default(),
            pose: Pose::NEUTRAL,
            bounds: PlausibilityConfig::default(),
            workspace,
            commanded: [[0.0; 3]; 2],
            history: [[0.0; 6]; 2],
            mpc,
        })
    }

    /// Saturate the input to `bounds` (default: the built-in
    /// `[plausibility]`).
    pub fn with_input_bounds(mut self, bounds: PlausibilityConfig) -> Self {
        self.bounds = bounds;
        self
    }

    /// The mode this washout runs in.
    pub fn mode(&self) -> WashoutMode {
        self.mode
    }

    /// Carry on from `previous` (a washout of the same platform and frame
    /// period, e.g. before a live parameter change): every filter state,
    /// the tilt, the pose and its margins are taken over, the parameters are
    /// this washout's. The states are the physical outputs (positions,
    /// velocities, angles) and each frame is discretized at the parameters
    /// of that frame, so the pose continues without a jump (bumpless).
    pub fn continue_from(&mut self, previous: &Washout) {
        self.trans = previous.trans;
        self.tilt_lpf = previous.tilt_lpf;
        self.tilt = previous.tilt;
        self.rot = previous.rot;
        self.lfsf_lpf = previous.lfsf_lpf;
        self.pose = previous.pose;
        self.pose_margins = previous.margins_of_pose();
        self.margins_due = false;
        self.pose_trig = previous.pose_trig;
        self.workspace.continue_from(&previous.workspace);
        self.commanded = previous.commanded;
        self.history = previous.history;
        self.mpc_continue_from(previous);
    }

    /// Back to neutral with every filter at rest.
    pub fn reset(&mut self) {
        self.trans = Default::default();
        self.tilt_lpf = Default::default();
        self.tilt = [0.0; 2];
        self.rot = Default::default();
        self.lfsf_lpf = Default::default();
        self.pose = Pose::NEUTRAL;
        self.pose_margins = self.margins.normalised_and_rotation(&Pose::NEUTRAL).0;
        self.margins_due = false;
        self.pose_trig = EulerTrig::of(&Pose::NEUTRAL);
        self.workspace.reset();
        self.commanded = [[0.0; 3]; 2];
        self.history = [[0.0; 6]; 2];
        if let Some(m) = self.mpc.as_mut() {
            m.start_from([0.0; 6], [0.0; 6]);
        }
    }

    /// Compute what the next [`Self::step`] needs from this one's pose (its
    /// workspace margins, the fuzzy tuner's inputs), if not done yet. `step`
    /// calls it first, so calling it is never needed; a process calls it
    /// after publishing a frame's pose, which takes the work off the path
    /// from input to platform. The results are the same either way.
    pub fn prepare_next(&mut self) {
        if self.margins_due {
            self.pose_margins = self.margins_of_pose();
            self.margins_due = false;
        }
    }

    /// Normalised margins of the present pose.
    fn margins_of_pose(&self) -> [f64; 6] {
        if self.margins_due {
            self.margins.normalised_with(&self.pose, &self.pose_trig)
        } else {
            self.pose_margins
        }
    }

    /// Frames in which the workspace stage's leg limits acted (and forward
    /// kinematics failures, never seen), since construction.
    pub fn workspace_counters(&self) -> (u64, u64) {
        (self.workspace.limited_frames, self.workspace.fk_failures)
    }

    /// One frame: vehicle specific force (m/s², vehicle frame, `(0, 0, +g)`
    /// at rest) and angular velocity (rad/s, vehicle frame, taken as Euler
    /// rates) in, platform pose out.
    pub fn step(
        &mut self,
        specific_force_mps2: &[f64; 3],
        angular_velocity_rad_s: &[f64; 3],
    ) -> WashoutOutput {
        let fl = self.filters(specific_force_mps2, angular_velocity_rad_s);
        let out = if self.mpc.is_some() {
            self.step_mpc(&fl)
        } else {
            self.step_classical(&fl)
        };
        self.history = [out.pose.to_array(), self.history[0]];
        out
    }

    /// The classical filters (and the fuzzy tuner): every mode runs them,
    /// so that the model-predictive mode's fallback and a switch of mode go
    /// on without a jump. Sets the filters' pose.
    fn filters(
        &mut self,
        specific_force_mps2: &[f64; 3],
        angular_velocity_rad_s: &[f64; 3],
    ) -> Filtered {
        let dt = self.dt;
        // Whatever arrives is saturated to plausible motion first (a NaN
        // would poison the filter states for good).
        let (mut sf, mut w) = (*specific_force_mps2, *angular_velocity_rad_s);
        saturate(&mut sf, &mut w, &self.bounds);
        let angular_velocity_rad_s = &w;
        // Gravity is expected on z: the filters see f − (0, 0, g).
        let f = [sf[0], sf[1], sf[2] - GRAVITY_MPS2];
        // Fuzzy inputs: margins of the last commanded pose, LFSF.
        self.prepare_next();
        let m = self.pose_margins;
        let mut lfsf = [0.0; 3];
        for i in 0..3 {
            lfsf[i] = self.lfsf_lpf[i].step(f[i], self.lfsf_omega[i], dt).abs();
        }
        let p = self.parameters(&m, &lfsf);

        // Translational channel: K·f high-passed and double-integrated.
        let mut position = [0.0; 3];
        for i in 0..3 {
            let o = self.trans[i].step(
                p.k[i] * f[i],
                p.w_hpf_d[i],
                self.zeta_t[i],
                self.return_omega[i],
                dt,
            );
            position[i] = o.position;
        }
        // Tilt coordination: low-pass K·f_x, K·f_y; asin; rate limit after.
        let mut target = [0.0; 2];
        for (j, (axis, sign)) in [(1, 1.0), (0, -1.0)].into_iter().enumerate() {
            // j = 0: roll from f_y; j = 1: pitch from f_x (−: nose up).
            let fl = self.tilt_lpf[axis].step(
                p.k[axis] * f[axis],
                p.w_lpf_d[axis],
                self.zeta_l[axis],
                dt,
            );
            let s = (fl / GRAVITY_MPS2).clamp(-self.max_sin_tilt, self.max_sin_tilt);
            target[j] = sign * s.asin();
        }
        let max_step = p.tilt_rate * dt;
        for j in 0..2 {
            self.tilt[j] = crate::filters::flush(
                self.tilt[j] + (target[j] - self.tilt[j]).clamp(-max_step, max_step),
            );
        }
        // Rotational channel: high-passed rates integrated to angles.
        let mut angle = [0.0; 3];
        for i in 0..3 {
            angle[i] = self.rot[i]
                .step(
                    self.rot_scale[i] * angular_velocity_rad_s[i],
                    p.w_hpf_theta[i],
                    dt,
                )
                .0;
        }
        self.pose = Pose {
            x_m: position[0],
            y_m: position[1],
            z_m: position[2],
            roll_rad: angle[0] + self.tilt[0],
            pitch_rad: angle[1] + self.tilt[1],
            yaw_rad: angle[2],
        };
        Filtered { f, w, m, lfsf, p }
    }

    /// The fixed and fuzzy modes: the filters' pose through the workspace
    /// stage.
    fn step_classical(&mut self, fl: &Filtered) -> WashoutOutput {
        let Filtered { m, lfsf, p, .. } = *fl;
        // The margins of the filters' pose are the next frame's fuzzy input:
        // computed by `prepare_next`, after this frame's pose has gone out.
        self.margins_due = true;
        self.pose_trig = EulerTrig::of(&self.pose);
        let r = self.pose_trig.matrix();
        // The last stage: inside the workspace and the leg limits.
        let (command, ws) = self.workspace.step(&self.pose, &r);
        let felt = self.felt_force(&command, (ws.scale == 1.0 && !ws.limited).then_some(&r));
        WashoutOutput {
            pose: command,
            platform_specific_force_mps2: felt,
            tuning: Tuning::of(&m, lfsf, &p),
            workspace: ws,
        }
    }

    /// The specific force felt on the pose `command`, platform frame, m/s²:
    /// `Rᵀ·(a + (0, 0, g))` with `a` the backward second difference of the
    /// commanded translation over this frame and the last two,
    /// `(p_k − 2·p_{k−1} + p_{k−2})/dt²`, and `R` the rotation of `command`
    /// (`rotation` when the caller has it). This is the acceleration of the
    /// poses actually sent, whatever the workspace stage did to them (a
    /// scale that changes from frame to frame, braked legs), so every score,
    /// plot and recording rebuilds it from the pose columns alone. Like the
    /// rates of the scores (backward differences of the angles), it lags the
    /// filters' instantaneous acceleration by about one frame.
    fn felt_force(
        &mut self,
        command: &Pose,
        rotation: Option<&nalgebra::Matrix3<f64>>,
    ) -> [f64; 3] {
        let dt = self.dt;
        let p0 = [command.x_m, command.y_m, command.z_m];
        let [p1, p2] = self.commanded;
        let a = Vector3::from(core::array::from_fn(|i| {
            (p0[i] - 2.0 * p1[i] + p2[i]) / (dt * dt)
        }));
        self.commanded = [p0, p1];
        let g = a + Vector3::new(0.0, 0.0, GRAVITY_MPS2);
        let felt = match rotation {
            Some(r) => r.transpose() * g,
            None => command.rotation().inverse_transform_vector(&g),
        };
        [felt.x, felt.y, felt.z]
    }

    /// This frame's parameters: fixed, or from the fuzzy tuner.
    fn parameters(&self, margins: &[f64; 6], lfsf: &[f64; 3]) -> Fixed {
        if self.mode != WashoutMode::Fuzzy {
            return self.fixed;
        }
        let mut x = [0.0; N_INPUTS];
        x[input::DL..input::DL + 6].copy_from_slice(margins);
        x[input::LFSF..input::LFSF + 3].copy_from_slice(lfsf);
        x[input::LFSF_XY] = lfsf[0].hypot(lfsf[1]);
        let y = self.engine.evaluate(&x);
        let pick3 = |at: usize| [y[at], y[at + 1], y[at + 2]];
        Fixed {
            w_hpf_d: pick3(out::W_HPF_D),
            w_lpf_d: [y[out::W_LPF_D], y[out::W_LPF_D + 1]],
            w_hpf_theta: pick3(out::W_HPF_THETA),
            k: pick3(out::K),
            tilt_rate: y[out::TILT_RATE],
        }
    }
}
