//! `hexacue`: the one binary of the stack. Its commands: the process graph
//! (`run`, `ctl`, and the hidden `node <stage>` that runs one process of
//! it), the offline simulator (`sim`, on the same [`chain::Chain`] as the
//! tests and benches), and config and kinematics queries.
//!
//! Exit codes: one fatal path, [`exit`].

pub mod bench;
pub mod chain;
pub mod cli;
pub mod ctl;
pub mod cue;
pub mod exit;
pub mod export;
pub mod geometry_cmd;
pub mod probe;
pub mod report;
pub mod run;
pub mod sim;
pub mod soak;
pub mod top;
