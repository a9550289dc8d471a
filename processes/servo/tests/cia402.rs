//! CiA 402 device control: the allowed transitions, the refused ones, the
//! statusword, and what each state does with torque and brake.

use crate::common;

use hexacue_common::config::servo::ServoConfig;
use hexacue_common::constants::FRAME_PERIOD_S;
use hexacue_common::Pose;
use hexacue_servo::controlword::*;
use hexacue_servo::{DriveFault, DriveState, LegLimits, ServoAxis};

use common::rig;

fn fresh_axis() -> ServoAxis {
    axis_with(&ServoConfig::default())
}

fn axis_with(cfg: &ServoConfig) -> ServoAxis {
    let rig = rig();
    let limits = LegLimits {
        min_m: rig.leg_min_m(),
        max_m: rig.leg_max_m(),
    };
    ServoAxis::new(
        cfg,
        limits,
        140.0,
        FRAME_PERIOD_S,
        rig.neutral_leg_length_m(),
    )
}

/// Run `n` substeps holding the weight share of a leg.
fn run(a: &mut ServoAxis, n: usize) {
    for _ in 0..n {
        a.set_target_position_m(a.demand_m());
        a.step_isolated(140.0, 338.0);
    }
}

#[test]
fn allowed_transitions_and_their_statuswords() {
    use DriveState::*;
    let mut a = fresh_axis();
    // Transition 1 happens on construction (after "not ready").
    assert_eq!(a.state(), SwitchOnDisabled);
    // 0x0250: switch on disabled + voltage enabled + remote.
    assert_eq!(a.statusword(), 0x0250);
    let steps: [(u16, DriveState, u16); 12] = [
        (SHUTDOWN, ReadyToSwitchOn, 0x0231),          // 2
        (SWITCH_ON, SwitchedOn, 0x0233),              // 3
        (ENABLE_OPERATION, OperationEnabled, 0x1237), // 4 (bit 12: CSP follows)
        (SWITCH_ON, SwitchedOn, 0x0233),              // 5
        (SHUTDOWN, ReadyToSwitchOn, 0x0231),          // 6
        (ENABLE_OPERATION, OperationEnabled, 0x1237), // 3 + 4
        (SHUTDOWN, ReadyToSwitchOn, 0x0231),          // 8
        (DISABLE_VOLTAGE, SwitchOnDisabled, 0x0250),  // 7
        (SHUTDOWN, ReadyToSwitchOn, 0x0231),
        (SWITCH_ON, SwitchedOn, 0x0233),
        (QUICK_STOP, SwitchOnDisabled, 0x0250), // 10
        (SHUTDOWN, ReadyToSwitchOn, 0x0231),
    ];
    for (cw, state, sw) in steps {
        a.set_controlword(cw);
        run(&mut a, 16);
        assert_eq!(a.state(), state, "after {cw:#06x}");
        assert_eq!(a.statusword(), sw, "statusword in {}", state.name());
        assert_eq!(DriveState::from_statusword(a.statusword()), state);
    }
    a.set_controlword(ENABLE_OPERATION);
    a.set_controlword(DISABLE_VOLTAGE); // 9
    assert_eq!(a.state(), SwitchOnDisabled);
}

#[test]
fn refused_transitions_leave_the_state_alone() {
    use DriveState::*;
    // From switch on disabled, only "shutdown" leads on.
    let mut a = fresh_axis();
    for cw in [SWITCH_ON, ENABLE_OPERATION, QUICK_STOP, FAULT_RESET] {
        a.set_controlword(cw);
        assert_eq!(a.state(), SwitchOnDisabled, "{cw:#06x}");
        a.set_controlword(DISABLE_VOLTAGE);
    }
    // A fault reset without a fault does nothing.
    a.set_controlword(SHUTDOWN);
    a.set_controlword(FAULT_RESET | SHUTDOWN);
    assert_eq!(a.state(), ReadyToSwitchOn);

    // Quick stop active → operation enabled (transition 16) is refused.
    let mut a = fresh_axis();
    a.set_controlword(SHUTDOWN);
    a.set_controlword(ENABLE_OPERATION);
    run(&mut a, 100);
    a.set_controlword(QUICK_STOP);
    assert_eq!(a.state(), QuickStopActive);
    assert_eq!(a.statusword() & 0x6F, 0x07);
    a.set_controlword(ENABLE_OPERATION);
    assert_eq!(a.state(), QuickStopActive);
    // It ends on the brake in switch on disabled (option code 2), and
    // "enable operation" there is refused too.
    run(&mut a, 1600);
    assert_eq!(a.state(), SwitchOnDisabled);
    assert!(a.brake_engaged());
    a.set_controlword(ENABLE_OPERATION);
    assert_eq!(a.state(), SwitchOnDisabled);

    // Fault: every command but a fault-reset edge is refused.
    let mut a = fresh_axis();
    a.set_controlword(SHUTDOWN);
    a.set_controlword(ENABLE_OPERATION);
    run(&mut a, 100);
    a.inject_current_spike_a(30.0);
    run(&mut a, 1);
    assert_eq!(a.state(), Fault);
    assert_eq!(a.fault(), Some(DriveFault::Overcurrent));
    assert_eq!(a.statusword() & 0x4F, 0x08);
    for cw in [
        SHUTDOWN,
        SWITCH_ON,
        ENABLE_OPERATION,
        QUICK_STOP,
        DISABLE_VOLTAGE,
    ] {
        a.set_controlword(cw);
        assert_eq!(a.state(), Fault, "{cw:#06x}");
    }
    // The 0 → 1 edge of bit 7 resets.
    a.set_controlword(FAULT_RESET);
    assert_eq!(a.state(), SwitchOnDisabled);
    assert_eq!(a.fault(), None);
    let mut a2 = fresh_axis();
    a2.set_controlword(SHUTDOWN);
    a2.set_controlword(ENABLE_OPERATION);
    run(&mut a2, 100);
    a2.inject_current_spike_a(30.0);
    a2.set_controlword(FAULT_RESET | ENABLE_OPERATION); // bit 7 already high …
    run(&mut a2, 1);
    assert_eq!(a2.state(), Fault);
    a2.set_controlword(FAULT_RESET); // … still high: no edge, refused
    assert_eq!(a2.state(), Fault);
    a2.set_controlword(DISABLE_VOLTAGE);
    a2.set_controlword(FAULT_RESET); // the edge
    assert_eq!(a2.state(), SwitchOnDisabled);
}

#[test]
fn fault_reaction_ignores_the_controlword_until_it_is_done() {
    // A one-frame timeout, so the stop is still under way when it trips.
    let mut cfg = ServoConfig::default();
    cfg.faults.command_timeout_frames = 1;
    let mut a = axis_with(&cfg);
    a.set_controlword(SHUTDOWN);
    a.set_controlword(ENABLE_OPERATION);
    // Move at 0.25 m/s, then stop sending setpoints: command timeout →
    // fault reaction (a ramp, long enough to watch from a moving start).
    let mut sp = a.position_m();
    for _ in 0..20 {
        sp += 0.005;
        a.set_target_position_m(sp);
        for _ in 0..320 {
            a.step_isolated(140.0, 338.0);
        }
    }
    for _ in 0..(4.0 * 320.0) as usize {
        a.step_isolated(140.0, 338.0);
        if a.state() == DriveState::FaultReactionActive {
            break;
        }
    }
    assert_eq!(a.state(), DriveState::FaultReactionActive);
    assert_eq!(a.statusword() & 0x4F, 0x0F);
    for cw in [DISABLE_VOLTAGE, ENABLE_OPERATION, FAULT_RESET] {
        a.set_controlword(cw);
        assert_eq!(a.state(), DriveState::FaultReactionActive, "{cw:#06x}");
    }
    for _ in 0..3200 {
        a.step_isolated(140.0, 338.0);
    }
    assert_eq!(a.state(), DriveState::Fault);
    assert_eq!(a.fault(), Some(DriveFault::CommandTimeout));
}

#[test]
fn brake_and_torque_follow_the_state() {
    use DriveState::*;
    let mut a = fresh_axis();
    let x0 = a.position_m();
    for (cw, state, brake) in [
        (DISABLE_VOLTAGE, SwitchOnDisabled, true),
        (SHUTDOWN, ReadyToSwitchOn, true),
        (SWITCH_ON, SwitchedOn, true),
        (ENABLE_OPERATION, OperationEnabled, false),
        (SWITCH_ON, SwitchedOn, true),
    ] {
        a.set_controlword(cw);
        run(&mut a, 3200);
        assert_eq!(a.state(), state);
        assert_eq!(a.brake_engaged(), brake, "{}", state.name());
        if brake {
            assert_eq!(a.iq_a(), 0.0, "no torque in {}", state.name());
        } else {
            assert!(a.iq_a() > 1.0, "holding the load in {}", state.name());
        }
        // The load never drops: brake or loop holds it.
        assert!((a.position_m() - x0).abs() < 1e-4, "{}", state.name());
    }
}

#[test]
fn drives_power_up_enables_all_six_axes() {
    let rig = rig();
    let mut d =
        hexacue_servo::ServoDrives::new(&ServoConfig::default(), rig.clone(), FRAME_PERIOD_S)
            .expect("drives");
    for i in 0..6 {
        assert_eq!(d.axis(i).state(), DriveState::SwitchOnDisabled);
        assert!(d.axis(i).brake_engaged());
    }
    d.power_up(&rig.inverse(&Pose::NEUTRAL)).expect("power up");
    assert!(d.all_enabled());
    for i in 0..6 {
        assert_eq!(d.statusword(i) & 0x6F, 0x27);
        assert!(!d.axis(i).brake_engaged());
    }
    // Outside the stroke is refused.
    let mut bad = rig.inverse(&Pose::NEUTRAL);
    bad[4] = 2.0;
    assert!(matches!(
        d.power_up(&bad),
        Err(hexacue_servo::ServoError::InitialLeg { axis: 4, .. })
    ));
}
