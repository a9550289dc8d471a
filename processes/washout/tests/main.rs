//! The integration tests of the washout, one test binary (each module was
//! a test file of its own).

hexacue_test_support::counting_allocator!();

mod behaviour;
mod common;
mod mpc;
mod no_alloc;
mod paper_claims;
