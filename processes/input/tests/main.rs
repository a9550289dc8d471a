//! The integration tests of the input sources and the input process, one
//! test binary (each module was a test file of its own).

hexacue_test_support::counting_allocator!();

mod common;
mod game_nonsense;
mod joystick_fifo;
mod no_alloc;
mod outsim_tilt;
mod outsim_udp;
