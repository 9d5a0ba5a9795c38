//! Where the registers are: the MicroGiant's map by default, configurable for other
//! firmware of the vendor device.

use serde::{Deserialize, Serialize};

use microgiant as mg;

/// One channel's register addresses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelRegisters {
    /// Time-stamp status word (bit 0 enables stamping).
    pub status: u16,
    /// Trigger mode select (0 normal, 1 skip, 2 delay).
    pub trigger_mode: u16,
    /// Skip / delay count.
    pub skip_delay: u16,
    /// Current counter (32-bit).
    pub counter: u16,
    /// Count of stamp register 1 (the newest); register `k` is `stride` further on.
    pub first_stamp: u16,
    /// Distance between stamp registers, words.
    pub stride: u16,
    /// Offset of the stamp's bits 49..32 from the stamp register's count.
    pub stamp_hi_offset: u16,
    /// Offset of the stamp's bits 31..0 from the stamp register's count.
    pub stamp_lo_offset: u16,
}

/// The register map of the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegisterMap {
    /// Freeze register (any write latches).
    pub freeze: u16,
    /// System time bits 49..32.
    pub system_time_hi: u16,
    /// System time bits 31..0.
    pub system_time_lo: u16,
    /// DAC output 1.
    pub dac: u16,
    /// Channels 1 and 2.
    pub channels: [ChannelRegisters; 2],
    /// ADC inputs 1 and 2 (12-bit raw values in bits 11..0), read after the freeze when the
    /// analog interpolator runs.
    #[serde(default = "default_adc")]
    pub adc: [u16; 2],
}

fn default_adc() -> [u16; 2] {
    mg::ADC_IN
}

impl Default for RegisterMap {
    /// The MicroGiant's map (thesis appendix C, and hw-sim's choices where it is silent).
    fn default() -> Self {
        let channel = |ch: usize| ChannelRegisters {
            status: mg::TS_STATUS[ch],
            trigger_mode: mg::TRIGGER_MODE[ch],
            skip_delay: mg::SKIP_DELAY[ch],
            counter: mg::QD_COUNTER[ch],
            first_stamp: mg::stamp_count(ch, 0),
            stride: mg::stamp_count(ch, 1) - mg::stamp_count(ch, 0),
            stamp_hi_offset: mg::stamp_hi(ch, 0) - mg::stamp_count(ch, 0),
            stamp_lo_offset: mg::stamp_lo(ch, 0) - mg::stamp_count(ch, 0),
        };
        RegisterMap {
            freeze: mg::FREEZE,
            system_time_hi: mg::SYSTEM_TIME_HI,
            system_time_lo: mg::SYSTEM_TIME_LO,
            dac: mg::DAC_OUT[0],
            channels: [channel(0), channel(1)],
            adc: mg::ADC_IN,
        }
    }
}
