//! The integration tests of the servo-drive emulator, one test binary (each module was
//! a test file of its own).

hexacue_test_support::counting_allocator!();

mod cia402;
mod common;
mod current_loop;
mod faults;
mod holding;
mod late_frames;
mod limits;
mod no_alloc;
mod tracking;
