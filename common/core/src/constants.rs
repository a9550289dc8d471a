//! Constants shared by every stage.

/// Standard gravity, m/s² (ISO 80000-3).
pub const GRAVITY_MPS2: f64 = 9.80665;

/// The frame period of the whole graph, s (the paper's 20 ms).
pub const FRAME_PERIOD_S: f64 = 0.020;

/// Frame period in nanoseconds.
pub const FRAME_PERIOD_NS: u64 = 20_000_000;

/// Number of legs / servo axes of a Stewart–Gough platform.
pub const LEG_COUNT: usize = 6;
