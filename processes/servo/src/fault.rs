//! Fault reasons, their CiA 301/402 emergency codes and how the drive reacts.

/// Why an axis faulted. The `u16` code ([`DriveFault::code`]) is the CiA 301 /
/// CiA 402 emergency error code a real drive would report (object 0x603F).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DriveFault {
    /// Instantaneous current above `servo.faults.overcurrent_a` (hardware
    /// trip).
    Overcurrent,
    /// Current-squared integral above the peak-for-`i2t_peak_time_s` budget.
    Overload,
    /// `|demand − actual|` above `servo.faults.following_error_limit_m`.
    FollowingError,
    /// End-of-stroke limit switch reached while moving outwards.
    EndOfStroke,
    /// DC bus below `servo.inverter.undervoltage_v`.
    DcBusUndervoltage,
    /// DC bus above `servo.inverter.overvoltage_v`.
    DcBusOvervoltage,
    /// No setpoint for `servo.faults.command_timeout_frames` frames.
    CommandTimeout,
}

/// What the drive does between a fault and the *fault* state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultReaction {
    /// Switch the power stage off and close the brake at once.
    PowerOff,
    /// Decelerate on a ramp at this rate (m/s²) under position control, then
    /// close the brake and switch off.
    Ramp(f64),
}

impl DriveFault {
    /// Every fault, for tables and tests.
    pub const ALL: [DriveFault; 7] = [
        DriveFault::Overcurrent,
        DriveFault::Overload,
        DriveFault::FollowingError,
        DriveFault::EndOfStroke,
        DriveFault::DcBusUndervoltage,
        DriveFault::DcBusOvervoltage,
        DriveFault::CommandTimeout,
    ];

    /// Emergency error code (CiA 301 / CiA 402).
    pub const fn code(self) -> u16 {
        match self {
            // 0x2320 short circuit / earth leakage (output side): the
            // hardware current trip.
            DriveFault::Overcurrent => 0x2320,
            // 0x2310 continuous overcurrent.
            DriveFault::Overload => 0x2310,
            // 0x8611 positioning controller: following error.
            DriveFault::FollowingError => 0x8611,
            // 0x8612 positioning controller: reference limit.
            DriveFault::EndOfStroke => 0x8612,
            // 0x3220 DC link undervoltage, 0x3210 DC link overvoltage.
            DriveFault::DcBusUndervoltage => 0x3220,
            DriveFault::DcBusOvervoltage => 0x3210,
            // 0x8130 life guard / heartbeat error (communication timeout).
            DriveFault::CommandTimeout => hexacue_common::wire::DRIVE_FAULT_COMMAND_TIMEOUT,
        }
    }

    /// The fault with emergency code `code`, if any.
    pub fn from_code(code: u16) -> Option<DriveFault> {
        DriveFault::ALL.into_iter().find(|f| f.code() == code)
    }

    /// Short name for logs and CSV.
    pub const fn name(self) -> &'static str {
        match self {
            DriveFault::Overcurrent => "overcurrent",
            DriveFault::Overload => "overload_i2t",
            DriveFault::FollowingError => "following_error",
            DriveFault::EndOfStroke => "end_of_stroke",
            DriveFault::DcBusUndervoltage => "dc_bus_undervoltage",
            DriveFault::DcBusOvervoltage => "dc_bus_overvoltage",
            DriveFault::CommandTimeout => "command_timeout",
        }
    }

    /// Reaction, given the configured quick-stop and fault decelerations.
    pub fn reaction(self, quick_stop_decel: f64, fault_decel: f64) -> FaultReaction {
        match self {
            // The power stage cannot be trusted: off and brake.
            DriveFault::Overcurrent
            | DriveFault::DcBusUndervoltage
            | DriveFault::DcBusOvervoltage => FaultReaction::PowerOff,
            // The master stopped talking: the configured quick stop.
            DriveFault::CommandTimeout => FaultReaction::Ramp(quick_stop_decel),
            DriveFault::Overload | DriveFault::FollowingError | DriveFault::EndOfStroke => {
                FaultReaction::Ramp(fault_decel)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_and_round_trip() {
        for f in DriveFault::ALL {
            assert_eq!(DriveFault::from_code(f.code()), Some(f));
            assert_ne!(f.code(), 0);
        }
        assert_eq!(DriveFault::from_code(0), None);
    }
}
