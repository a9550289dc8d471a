//! The model-predictive mode's frame and its hand-overs (a submodule of
//! the washout, for its state): [`crate::mpc`] plans, the classical filters
//! run alongside on the same platform state, the workspace stage's leg
//! limits stay the last stage.

use std::time::Duration;

use hexacue_common::Pose;

use super::{Filtered, Tuning, Washout, WashoutOutput};
use crate::euler::EulerTrig;
use crate::mpc::MpcStats;

impl Washout {
    /// Apply the wall-clock budget `[washout.mpc] budget_ms` to each solve
    /// (the washout process does; without it — `hexacue sim`, the tests —
    /// the output depends on the input alone). No effect in the other modes.
    pub fn with_mpc_budget(mut self, budget_ms: f64) -> Self {
        if let Some(m) = self.mpc.as_mut() {
            m.set_budget(Some(Duration::from_secs_f64(budget_ms * 1e-3)));
        }
        self
    }

    /// Solves, fallbacks and solve times of the model-predictive mode
    /// (`None` in the other modes).
    pub fn mpc_stats(&self) -> Option<&MpcStats> {
        self.mpc.as_deref().map(|m| &m.stats)
    }

    /// Test hook: the next `frames` solves fail as if the solver had not
    /// converged, so the fallback to the classical output can be tested.
    /// Not for use outside tests; no effect in the other modes.
    pub fn inject_mpc_failures(&mut self, frames: u64) {
        if let Some(m) = self.mpc.as_mut() {
            m.inject_failures = frames;
        }
    }

    /// The model-predictive state on a live change: carried over from a
    /// washout in this mode, else started at the commanded pose and its
    /// velocity.
    pub(super) fn mpc_continue_from(&mut self, previous: &Washout) {
        let dt = self.dt;
        let Some(m) = self.mpc.as_mut() else {
            return;
        };
        match previous.mpc.as_deref() {
            Some(pm) => {
                m.pos = pm.pos;
                m.vel = pm.vel;
                m.u_prev = pm.u_prev;
                m.stats = pm.stats.clone();
            }
            None => {
                let [h0, h1] = previous.history;
                m.start_from(h0, core::array::from_fn(|d| (h0[d] - h1[d]) / dt));
            }
        }
    }

    /// One frame in the model-predictive mode.
    pub(super) fn step_mpc(&mut self, fl: &Filtered) -> WashoutOutput {
        let dt = self.dt;
        let r = [fl.f[0], fl.f[1], fl.f[2], fl.w[0], fl.w[1], fl.w[2]];
        let mpc = self.mpc.as_mut().expect("the model-predictive mode");
        // The plan's first frame, or the classical filters' pose (which
        // went on from the platform state of the last frame).
        let (raw, model_vel) = match mpc.solve(&r) {
            Ok(u) => {
                let (p, v) = mpc.predict(&u);
                (Pose::from_array(p), Some(v))
            }
            Err(_) => (self.pose, None),
        };
        let trig = EulerTrig::of(&raw);
        let (command, ws) = self.workspace.step_unscaled(&raw, &trig.matrix());
        let c = command.to_array();
        let vel = match model_vel {
            Some(v) if !ws.limited => v,
            _ => core::array::from_fn(|d| (c[d] - mpc.pos[d]) / dt),
        };
        mpc.advance(c, vel, &r);
        // The classical filters go on from the commanded state.
        for i in 0..3 {
            self.trans[i].set_motion(c[i], vel[i]);
        }
        for j in 0..2 {
            self.tilt[j] = c[3 + j] - self.rot[j].angle();
        }
        self.rot[2].set_angle(c[5]);
        self.pose = command;
        self.pose_trig = EulerTrig::of(&command);
        self.margins_due = true;
        // Felt force of the commanded pose (as in every mode).
        let rot = self.pose_trig.matrix();
        let felt = self.felt_force(&command, Some(&rot));
        let (m, p) = (fl.m, fl.p);
        WashoutOutput {
            pose: command,
            platform_specific_force_mps2: felt,
            tuning: Tuning::of(&m, fl.lfsf, &p),
            workspace: ws,
        }
    }
}
