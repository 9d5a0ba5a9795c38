//! The bits of [`EstimateSample::analog_flags`](crate::EstimateSample::analog_flags): the
//! estimator's `AnalogFlags`, copied bit for bit so that this crate depends on no other crate
//! of ours (the daemon's tests check that the copies match). Bits never change meaning.

/// An ADC sample is at the end of its range.
pub const ANALOG_SATURATED: u32 = 1 << 0;
/// A channel is dead (its code stood still too long, or while the counter moved).
pub const ANALOG_DEAD_CHANNEL: u32 = 1 << 1;
/// The signals are at the centre of the Lissajous figure: no angle.
pub const ANALOG_ZERO_RADIUS: u32 = 1 << 2;
/// The analog position and the digital count disagree.
pub const ANALOG_DISAGREES_WITH_COUNT: u32 = 1 << 3;
/// No calibration table: the position is the rough one.
pub const ANALOG_UNCALIBRATED: u32 = 1 << 4;
/// The analog position is unusable; `analog_position` is the digital one.
pub const ANALOG_INVALID: u32 = 1 << 5;
/// The signals' radius is out of its band (a stuck or mis-scaled channel, interference).
pub const ANALOG_BAD_RADIUS: u32 = 1 << 6;

/// Every analog flag with its name, in bit order.
pub const ANALOG_FLAG_NAMES: [(u32, &str); 7] = [
    (ANALOG_SATURATED, "ANALOG_SATURATED"),
    (ANALOG_DEAD_CHANNEL, "ANALOG_DEAD_CHANNEL"),
    (ANALOG_ZERO_RADIUS, "ANALOG_ZERO_RADIUS"),
    (ANALOG_DISAGREES_WITH_COUNT, "ANALOG_DISAGREES_WITH_COUNT"),
    (ANALOG_UNCALIBRATED, "ANALOG_UNCALIBRATED"),
    (ANALOG_INVALID, "ANALOG_INVALID"),
    (ANALOG_BAD_RADIUS, "ANALOG_BAD_RADIUS"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analog_flags_are_distinct_single_bits() {
        let mut seen = 0u32;
        for (bit, name) in ANALOG_FLAG_NAMES {
            assert_eq!(bit.count_ones(), 1, "{name}");
            assert_eq!(seen & bit, 0, "{name} repeats a bit");
            assert!(name.starts_with("ANALOG_"), "{name}");
            seen |= bit;
        }
        assert_eq!(seen, 0x7F);
    }
}
