//! The integration tests of the kinematics and the supervisor, one test binary (each module was
//! a test file of its own).

hexacue_test_support::counting_allocator!();

mod no_alloc;
mod supervisor_no_alloc;
