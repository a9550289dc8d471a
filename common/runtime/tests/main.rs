//! The integration tests of the node runtime, one test binary (each module was
//! a test file of its own).

/// Counts allocations per thread (the no-allocation test).
#[global_allocator]
static ALLOC: hexacue_common::alloc::CountingAlloc = hexacue_common::alloc::CountingAlloc;

mod no_alloc;
mod ports;
