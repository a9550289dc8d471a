//! The offline simulator: the chain of the graph in one process, in
//! lock-step, and what is built on it.
//!
//! Layers, each using only those above it:
//!
//! - [`chain`]: scenario → dynamics → washout → supervisor → servo, one
//!   frame per [`chain::Chain::step`] (the sim, the tests, the benches);
//! - [`record`]: a frame's CSV columns (`hexacue sim --out`, also what
//!   `hexacue export` writes for a recording);
//! - [`summary`]: a ride's peaks and limit violations;
//! - [`sweep`]: the frequency sweep (`hexacue sim --sweep`);
//! - [`cue`]: the cue-quality scores and the table of the built-in rides
//!   (`hexacue sim --cue-table`);
//! - [`command`]: `hexacue sim`;
//! - [`rides`]: the named, versioned ride sets of the cue benchmark and
//!   the tuner (`cue-set-v1`);
//! - [`bench_cue`]: `hexacue bench cue`, every ride under every washout
//!   variant, table and JSON;
//! - [`cmaes`]: a small CMA-ES (Hansen's tutorial);
//! - [`tune`]: `hexacue tune`, the washout's parameters for the rig.

pub mod bench_cue;
pub mod chain;
pub mod cmaes;
pub mod command;
pub mod cue;
pub mod record;
pub mod rides;
pub mod summary;
pub mod sweep;
pub mod tune;
