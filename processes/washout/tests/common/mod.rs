//! Helpers shared by the integration tests (each test binary includes this
//! module and uses part of it).

#![allow(dead_code)]

use hexacue_common::Pose;
use hexacue_kinematics::StewartPlatform;

/// Smallest distance of any leg from its nearest limit, m (< 0: past it).
pub fn leg_gap(rig: &StewartPlatform, pose: &Pose) -> f64 {
    rig.inverse(pose)
        .iter()
        .map(|l| (l - rig.leg_min_m()).min(rig.leg_max_m() - l))
        .fold(f64::INFINITY, f64::min)
}
