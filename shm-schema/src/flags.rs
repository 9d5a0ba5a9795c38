//! The bits of [`EstimateSample::flags`](crate::EstimateSample::flags) and
//! [`RawSnapshot::flags`](crate::RawSnapshot::flags).
//!
//! The low 16 bits are the estimator's quality flags (`estimator::Flags`), copied here bit for
//! bit so that this crate depends on no other crate of ours (the daemon's tests check that the
//! copies match). The high 16 bits are the daemon's. Bits never change meaning; new ones are
//! only added.

/// Mask of the estimator's bits (0..=15).
pub const ESTIMATOR_FLAGS_MASK: u32 = 0x0000_FFFF;
/// Mask of the daemon's bits (16..=31).
pub const DAEMON_FLAGS_MASK: u32 = 0xFFFF_0000;

/// Estimator: no usable time stamp yet, the position is the plain count.
pub const FLAG_NO_STAMPS: u32 = 1 << 0;
/// Estimator: the extrapolation left the current count's cell and was clamped to it.
pub const FLAG_CLAMPED: u32 = 1 << 1;
/// Estimator: the velocity was bounded by the time since the last transition (standstill,
/// very low speed or a sudden stop).
pub const FLAG_VELOCITY_BOUNDED: u32 = 1 << 2;
/// Estimator: fewer stamps than configured or a degenerate window; a lower order was fitted.
pub const FLAG_REDUCED_ORDER: u32 = 1 << 3;
/// Estimator: more transitions happened than the device stored; the newest were used.
pub const FLAG_LOST_TRANSITIONS: u32 = 1 << 4;
/// Estimator: a stamp's direction could not be told from the counts and was guessed.
pub const FLAG_DIRECTION_GUESSED: u32 = 1 << 5;
/// Estimator: no velocity information (the plain count).
pub const FLAG_NO_VELOCITY: u32 = 1 << 6;
/// Estimator: the model's dynamic correction would have moved the estimate by more than its
/// bound (or was not finite) and was clamped.
pub const FLAG_CORRECTION_CLAMPED: u32 = 1 << 12;

/// Daemon: the previous cycle overran its deadline (one or more deadlines were missed; the
/// loop kept its phase, and the cycle numbers skip the missed ones).
pub const FLAG_DEADLINE_MISSED: u32 = 1 << 16;
/// Daemon: real-time scheduling (SCHED_FIFO, mlockall) was not obtained; running best effort.
pub const FLAG_RT_NOT_OBTAINED: u32 = 1 << 17;
/// Daemon: the command watchdog tripped (no fresh command while a controller is attached);
/// the DAC was forced to 0 V.
pub const FLAG_WATCHDOG_TRIPPED: u32 = 1 << 18;
/// Daemon: the device failed this cycle (read, write or disconnect); the DAC is at 0 V and
/// the estimate is not a measurement.
pub const FLAG_DEVICE_ERROR: u32 = 1 << 19;
/// Daemon: an impossible count jump (a glitch) was seen on the estimated channel.
pub const FLAG_GLITCH: u32 = 1 << 20;
/// Daemon: the command was clamped to the configured output limit.
pub const FLAG_OUTPUT_CLAMPED: u32 = 1 << 21;
/// Daemon: the device's five-deep registers overflowed since the previous freeze.
pub const FLAG_LOST_STAMPS: u32 = 1 << 22;
/// Daemon: no controller is attached; the DAC is held at 0 V.
pub const FLAG_NO_CONTROLLER: u32 = 1 << 23;
/// Daemon: the first cycle after a device reconnect; the estimator history was reset.
pub const FLAG_DEVICE_RECONNECTED: u32 = 1 << 24;
/// Daemon: the estimate is a prediction for the freeze time plus the configured horizon.
pub const FLAG_PREDICTED: u32 = 1 << 25;
/// Daemon: the daemon is shutting down; this is one of its last samples and the DAC is at 0 V.
pub const FLAG_STOPPING: u32 = 1 << 26;
/// Daemon: the device's freeze time did not advance (a stuck system-time register); the
/// position is the plain count and the velocity the last one estimated.
pub const FLAG_TIME_STUCK: u32 = 1 << 27;
/// Daemon: the estimate was not a finite number; the position is the plain count and the
/// velocity and acceleration are 0.
pub const FLAG_NOT_FINITE: u32 = 1 << 28;

/// Every defined flag with its name (without the `FLAG_` prefix), lowest bit first: for
/// printing flags in status lines and logs.
pub const FLAG_NAMES: [(u32, &str); 21] = [
    (FLAG_NO_STAMPS, "NO_STAMPS"),
    (FLAG_CLAMPED, "CLAMPED"),
    (FLAG_VELOCITY_BOUNDED, "VELOCITY_BOUNDED"),
    (FLAG_REDUCED_ORDER, "REDUCED_ORDER"),
    (FLAG_LOST_TRANSITIONS, "LOST_TRANSITIONS"),
    (FLAG_DIRECTION_GUESSED, "DIRECTION_GUESSED"),
    (FLAG_NO_VELOCITY, "NO_VELOCITY"),
    (FLAG_CORRECTION_CLAMPED, "CORRECTION_CLAMPED"),
    (FLAG_DEADLINE_MISSED, "DEADLINE_MISSED"),
    (FLAG_RT_NOT_OBTAINED, "RT_NOT_OBTAINED"),
    (FLAG_WATCHDOG_TRIPPED, "WATCHDOG_TRIPPED"),
    (FLAG_DEVICE_ERROR, "DEVICE_ERROR"),
    (FLAG_GLITCH, "GLITCH"),
    (FLAG_OUTPUT_CLAMPED, "OUTPUT_CLAMPED"),
    (FLAG_LOST_STAMPS, "LOST_STAMPS"),
    (FLAG_NO_CONTROLLER, "NO_CONTROLLER"),
    (FLAG_DEVICE_RECONNECTED, "DEVICE_RECONNECTED"),
    (FLAG_PREDICTED, "PREDICTED"),
    (FLAG_STOPPING, "STOPPING"),
    (FLAG_TIME_STUCK, "TIME_STUCK"),
    (FLAG_NOT_FINITE, "NOT_FINITE"),
];

/// [`Command::flags`](crate::Command::flags): apply [`Command::volts`](crate::Command::volts).
/// A command without it asks for 0 V (the controller is attached but holding the output off).
pub const COMMAND_ENABLE: u32 = 1 << 0;
/// [`Command::flags`](crate::Command::flags): go to 0 V now, whatever the other bits say
/// (a controller stopping cleanly sends this last).
pub const COMMAND_ZERO: u32 = 1 << 1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_distinct_single_bits_in_the_right_half() {
        let mut seen = 0u32;
        for (bit, name) in FLAG_NAMES {
            assert_eq!(bit.count_ones(), 1, "{name}");
            assert_eq!(seen & bit, 0, "{name} repeats a bit");
            seen |= bit;
        }
        assert_eq!(seen & ESTIMATOR_FLAGS_MASK, 0x7F | FLAG_CORRECTION_CLAMPED);
        assert_eq!(ESTIMATOR_FLAGS_MASK | DAEMON_FLAGS_MASK, u32::MAX);
        assert_eq!(ESTIMATOR_FLAGS_MASK & DAEMON_FLAGS_MASK, 0);
    }
}
