//! The stack's integration tests, one binary: the CLI (`cli`), the offline
//! simulator and its chain (`sim`, `chain`), the cue-quality table
//! (`cue`), the launcher with fault programs (`launcher`), the process
//! graph (`graph`), the recorder and live parameters (`recorder`, with the
//! spec-only MCAP reader `mcap_spec`), the timing benchmark (`bench`).

mod bench;
mod chain;
mod cli;
mod cue;
mod export;
mod faults;
mod graph;
mod inputs;
mod launcher;
mod mcap_spec;
mod recorder;
mod report;
mod rides;
mod sim;
