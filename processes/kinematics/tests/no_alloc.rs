//! The per-frame calls (inverse, jacobian, forward, condition_number,
//! is_reachable, distance_to_boundary) never touch the heap: a counting
//! global allocator (per thread, so parallel tests cannot interfere) sees no
//! allocation while they run.

use hexacue_common::{config::kinematics::KinematicsConfig, Pose};
use hexacue_kinematics::StewartPlatform;
use hexacue_test_support::{assert_allocator_counts, thread_allocations};

#[test]
fn per_frame_calls_do_not_allocate() {
    let rig = StewartPlatform::new(&KinematicsConfig::default()).expect("default geometry");
    let pose = Pose {
        x_m: 0.03,
        y_m: -0.02,
        z_m: 0.04,
        roll_rad: 0.05,
        pitch_rad: -0.04,
        yaw_rad: 0.03,
    };
    let guess = Pose { x_m: 0.02, ..pose };
    let dir = [0.3, 0.1, -0.5, 0.2, 0.0, -0.1];
    assert_allocator_counts();
    let before = thread_allocations();
    let legs = rig.inverse(&pose);
    let jac = rig.jacobian(&pose);
    let fk = rig.forward(&legs, &guess);
    let cond = rig.condition_number(&pose);
    let reach = rig.is_reachable(&pose);
    let s = rig.distance_to_boundary(&pose, &dir);
    let lim = rig.single_axis_limits();
    let after = thread_allocations();
    std::hint::black_box((legs, jac, &fk, cond, reach, s, lim));
    assert_eq!(after, before, "per-frame kinematics allocated");
    assert!(fk.is_ok() && reach && s > 0.0 && cond < 10.0);
}
