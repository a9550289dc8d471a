//! The stack's integration tests, one binary: the CLI (`cli`), the offline
//! simulator and its chain (`sim`, `chain`), the launcher with fault
//! programs (`launcher`), the process graph (`graph`).

mod chain;
mod cli;
mod graph;
mod launcher;
mod mcap_spec;
mod recorder;
mod sim;
