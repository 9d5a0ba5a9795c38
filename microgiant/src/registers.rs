//! Addresses, bits, modes and widths: documented on the crate's front page.

/// Number of (count, stamp) register pairs per channel (thesis section 5.2.2): the stamp
/// depth. The estimator's `REGISTER_DEPTH` and shm-schema's `STAMP_REGISTERS` must equal it
/// (checked at compile time where the daemon joins them).
pub const STAMP_SLOTS: usize = 5;
/// Number of encoder (time-stamping) channels (thesis).
pub const CHANNELS: usize = 2;
/// Number of DAC outputs and of ADC inputs (simulator choice: two of each).
pub const ANALOG_CHANNELS: usize = 2;

/// The stamp clock, Hz (thesis: 20 MHz, 50 ns a tick).
pub const CLOCK_HZ: f64 = 20e6;
/// Delay-mode resolution, seconds per unit of the skip / delay register: 25 µs as measured
/// in the thesis (section 5.3.1); the user manual says 102.4 µs.
pub const DELAY_RESOLUTION_S: f64 = 25e-6;

/// Width of the time stamps and of the system time, bits (thesis: bits 49..0).
pub const STAMP_BITS: u32 = 50;
/// Mask of a 50-bit stamp.
pub const STAMP_MASK: u64 = (1 << STAMP_BITS) - 1;
/// Largest raw ADC value (12 bits; simulator choice for the ADC's width).
pub const ADC_MAX: u16 = 0x0FFF;
/// The ADC code of zero volts, the middle of the bipolar range (simulator choice, with
/// [`ADC_MAX`]).
pub const ADC_MID: u16 = 0x0800;
/// DAC full-scale voltage: raw `-32768` is `-DAC_FULL_SCALE_V`, raw `32767` just below `+`
/// (simulator choice).
pub const DAC_FULL_SCALE_V: f64 = 10.0;

/// Freeze register address.
pub const FREEZE: u16 = 0xA2;
/// System time bits 49..32.
pub const SYSTEM_TIME_HI: u16 = 0xA4;
/// System time bits 31..0.
pub const SYSTEM_TIME_LO: u16 = 0xA6;
/// Quadrature trigger mode select, per channel.
pub const TRIGGER_MODE: [u16; CHANNELS] = [0x51, 0x52];
/// Time-stamp status word, per channel.
pub const TS_STATUS: [u16; CHANNELS] = [0xB0, 0xD0];
/// Skip / delay count, per channel.
pub const SKIP_DELAY: [u16; CHANNELS] = [0xB1, 0xD1];
/// Current quadrature counter, per channel (simulator choice).
pub const QD_COUNTER: [u16; CHANNELS] = [0x40, 0x42];
/// DAC outputs (simulator choice).
pub const DAC_OUT: [u16; ANALOG_CHANNELS] = [0x60, 0x61];
/// ADC inputs (simulator choice).
pub const ADC_IN: [u16; ANALOG_CHANNELS] = [0x70, 0x71];

/// Status word bit 0: time stamping enabled.
pub const STATUS_ENABLE: u16 = 0x0001;
/// Status word bit 8: new transitions stored since the previous freeze.
pub const STATUS_NEW: u16 = 0x0100;
/// Status word bit 9: more than five transitions stored since the previous freeze.
pub const STATUS_OVERRUN: u16 = 0x0200;
/// Status word bits the host can write.
pub const STATUS_WRITABLE: u16 = 0x00FF;

/// Trigger mode select value: store every transition (simulator choice for the value).
pub const MODE_NORMAL: u16 = 0;
/// Trigger mode select value: skip mode (simulator choice for the value).
pub const MODE_SKIP: u16 = 1;
/// Trigger mode select value: delay mode (simulator choice for the value).
pub const MODE_DELAY: u16 = 2;

/// Address of the quadrature count of stamp register `slot` (0 = register 1, newest).
pub const fn stamp_count(channel: usize, slot: usize) -> u16 {
    TS_STATUS[channel] + 2 + 6 * slot as u16
}

/// Address of bits 49..32 of the time stamp of stamp register `slot`.
pub const fn stamp_hi(channel: usize, slot: usize) -> u16 {
    stamp_count(channel, slot) + 2
}

/// Address of bits 31..0 of the time stamp of stamp register `slot`.
pub const fn stamp_lo(channel: usize, slot: usize) -> u16 {
    stamp_count(channel, slot) + 4
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_stamp_addresses() {
        let ch1_counts = [0xB2, 0xB8, 0xBE, 0xC4, 0xCA];
        let ch2_counts = [0xD2, 0xD8, 0xDE, 0xE4, 0xEA];
        let ch1_hi = [0xB4, 0xBA, 0xC0, 0xC6, 0xCC];
        let ch1_lo = [0xB6, 0xBC, 0xC2, 0xC8, 0xCE];
        for slot in 0..STAMP_SLOTS {
            assert_eq!(stamp_count(0, slot), ch1_counts[slot]);
            assert_eq!(stamp_count(1, slot), ch2_counts[slot]);
            assert_eq!(stamp_hi(0, slot), ch1_hi[slot]);
            assert_eq!(stamp_lo(0, slot), ch1_lo[slot]);
            assert_eq!(stamp_hi(1, slot), ch1_hi[slot] + 0x20);
        }
    }
}
