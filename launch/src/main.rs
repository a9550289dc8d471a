//! `hexacue`: the one binary. Everything lives in the library; this only
//! maps its result to an exit code (see [`hexacue::cli::main`] and
//! [`hexacue::exit`]).

/// Counts allocations, so each process can report what its frame loop
/// allocates after warm-up (it forwards to the system allocator).
#[global_allocator]
static ALLOC: hexacue_common::alloc::CountingAlloc = hexacue_common::alloc::CountingAlloc;

fn main() {
    std::process::exit(hexacue::cli::main());
}
