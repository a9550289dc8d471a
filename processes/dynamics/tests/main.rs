//! The integration tests of the bicycle dynamics, one test binary (each module was
//! a test file of its own).

hexacue_test_support::counting_allocator!();

mod adaptive;
mod any_ride;
mod no_alloc;
mod physics;
mod terrain_output;
