//! The MicroGiant register map: every address the simulated device answers to.
//!
//! Addresses are 16-bit *word* addresses, as in the vendor calls of the thesis (appendix C.1):
//! a 32-bit register occupies two consecutive addresses, low word first (`addr` holds bits
//! 15..0, `addr + 1` bits 31..16). [`get_long`](crate::MicroGiant::get_long) reads a 32-bit
//! register at its base address (or a 16-bit register, zero-extended);
//! [`get_word`](crate::MicroGiant::get_word) reads a 16-bit register, or either half of a
//! 32-bit one.
//!
//! | address (ch1 / ch2) | width | access | register | source |
//! |---|---|---|---|---|
//! | `0x51` / `0x52` | 16 | rw | quadrature trigger mode select: storage mode `0` normal, `1` skip, `2` delay | thesis (addresses); values: simulator choice |
//! | `0xB0` / `0xD0` | 16 | rw + ro | time-stamp status word (bits below) | thesis (addresses) |
//! | `0xB1` / `0xD1` | 16 | rw | skip / delay count | thesis (`0xB1`); `0xD1`: simulator choice, same layout |
//! | `0xB2 + 6k` / `0xD2 + 6k` | 32 | ro, frozen | stamp register `k+1` (k = 0..4): quadrature count | thesis |
//! | `0xB4 + 6k` / `0xD4 + 6k` | 32 | ro, frozen | stamp register `k+1`: time stamp bits 49..32 | thesis (ch1), same layout (ch2) |
//! | `0xB6 + 6k` / `0xD6 + 6k` | 32 | ro, frozen | stamp register `k+1`: time stamp bits 31..0 | thesis (ch1), same layout (ch2) |
//! | `0xA2` | 16 | wo | freeze: any write latches all frozen registers at once | thesis |
//! | `0xA4` | 32 | ro, frozen | system time at the freeze, bits 49..32 | thesis |
//! | `0xA6` | 32 | ro, frozen | system time at the freeze, bits 31..0 | thesis |
//! | `0x40` / `0x42` | 32 | ro, frozen | current quadrature counter (32-bit, wrapping) | simulator choice |
//! | `0x60` / `0x61` | 16 | rw | DAC output, two's complement, ±10 V full scale | simulator choice |
//! | `0x70` / `0x71` | 16 | ro, live | ADC input, 12-bit raw value in bits 11..0 | simulator choice |
//!
//! Stamp register 1 holds the newest stored transition, register 5 the oldest (thesis
//! section 5.2.2: on each stored transition register 1 moves to register 2, and so on).
//!
//! Time-stamp status word bits:
//! - bit 0 (rw): enable time stamping. The counter counts regardless; transitions are stored
//!   only while this bit is set.
//! - bits 7..1 (rw): stored and read back, no effect in the simulator (the seed writes `0x0004`
//!   here before enabling; the storage mode itself is the trigger mode select register).
//! - bit 8 (ro, frozen): at least one transition was stored between the previous freeze and
//!   this one.
//! - bit 9 (ro, frozen): more than five transitions were stored between the previous freeze
//!   and this one, so the stamp registers no longer hold all of them.
//! - bits 15..10: read as zero. Writes to bits 15..8 are ignored.
//!
//! Skip / delay count `s`: in skip mode, after a stored transition the next `s` transitions are
//! not stored and the `(s+1)`-th is; in delay mode, transitions are not stored for
//! `s × delay resolution` after a stored one (see [`DeviceConfig`](crate::DeviceConfig) and
//! [`TriggerMode`](crate::TriggerMode)). Writing the mode, the skip / delay count or the
//! enable bit restarts the pattern: the next transition is stored. The register is 16 bits, so
//! the thesis's skip value 65536 and delay value 65536 (6.7 s at the manual's 102.4 µs) are
//! out of reach: the largest is 65535.

/// Number of (count, stamp) register pairs per channel.
pub const STAMP_SLOTS: usize = 5;
/// Number of encoder (time-stamping) channels.
pub const CHANNELS: usize = 2;
/// Number of DAC outputs and of ADC inputs.
pub const ANALOG_CHANNELS: usize = 2;

/// Width of the time stamps and of the system time, bits.
pub const STAMP_BITS: u32 = 50;
/// Mask of a 50-bit stamp.
pub const STAMP_MASK: u64 = (1 << STAMP_BITS) - 1;
/// Largest raw ADC value (12 bits).
pub const ADC_MAX: u16 = 0x0FFF;
/// DAC full-scale voltage: raw `-32768` is `-DAC_FULL_SCALE_V`, raw `32767` just below `+`.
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

/// Trigger mode select value: store every transition.
pub const MODE_NORMAL: u16 = 0;
/// Trigger mode select value: skip mode.
pub const MODE_SKIP: u16 = 1;
/// Trigger mode select value: delay mode.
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

/// A register of the device, decoded from an address.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Register {
    Freeze,
    SystemTimeHi,
    SystemTimeLo,
    TriggerMode(usize),
    TsStatus(usize),
    SkipDelay(usize),
    StampCount(usize, usize),
    StampHi(usize, usize),
    StampLo(usize, usize),
    QdCounter(usize),
    DacOut(usize),
    AdcIn(usize),
}

/// Which part of a register an address names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Half {
    /// The register's base address (a 16-bit register, or bits 15..0 of a 32-bit one).
    Base,
    /// Bits 31..16 of a 32-bit register.
    High,
}

impl Register {
    /// Decodes an address, or `None` when nothing answers there.
    pub(crate) fn decode(addr: u16) -> Option<(Register, Half)> {
        Self::decode_base(addr)
            .map(|reg| (reg, Half::Base))
            .or_else(|| Self::decode_high_half(addr))
    }

    fn decode_high_half(addr: u16) -> Option<(Register, Half)> {
        let base = addr.checked_sub(1)?;
        let reg = Self::decode_base(base)?;
        reg.is_long().then_some((reg, Half::High))
    }

    fn decode_base(addr: u16) -> Option<Register> {
        match addr {
            FREEZE => Some(Register::Freeze),
            SYSTEM_TIME_HI => Some(Register::SystemTimeHi),
            SYSTEM_TIME_LO => Some(Register::SystemTimeLo),
            _ => Self::decode_per_channel(addr),
        }
    }

    fn decode_per_channel(addr: u16) -> Option<Register> {
        for ch in 0..CHANNELS {
            if addr == TRIGGER_MODE[ch] {
                return Some(Register::TriggerMode(ch));
            }
            if addr == TS_STATUS[ch] {
                return Some(Register::TsStatus(ch));
            }
            if addr == SKIP_DELAY[ch] {
                return Some(Register::SkipDelay(ch));
            }
            if addr == QD_COUNTER[ch] {
                return Some(Register::QdCounter(ch));
            }
            if let Some(reg) = Self::decode_stamp(ch, addr) {
                return Some(reg);
            }
        }
        for ch in 0..ANALOG_CHANNELS {
            if addr == DAC_OUT[ch] {
                return Some(Register::DacOut(ch));
            }
            if addr == ADC_IN[ch] {
                return Some(Register::AdcIn(ch));
            }
        }
        None
    }

    fn decode_stamp(ch: usize, addr: u16) -> Option<Register> {
        let offset = addr.checked_sub(stamp_count(ch, 0))?;
        let slot = usize::from(offset / 6);
        if slot >= STAMP_SLOTS {
            return None;
        }
        match offset % 6 {
            0 => Some(Register::StampCount(ch, slot)),
            2 => Some(Register::StampHi(ch, slot)),
            4 => Some(Register::StampLo(ch, slot)),
            _ => None,
        }
    }

    /// Whether the register is 32 bits wide (two addresses).
    pub(crate) fn is_long(self) -> bool {
        matches!(
            self,
            Register::SystemTimeHi
                | Register::SystemTimeLo
                | Register::StampCount(..)
                | Register::StampHi(..)
                | Register::StampLo(..)
                | Register::QdCounter(_)
        )
    }

    /// Index into the frozen register file, for registers latched by a freeze.
    pub(crate) fn frozen_index(self) -> Option<usize> {
        const PER_CHANNEL: usize = 2 + 3 * STAMP_SLOTS;
        let per_channel = |ch: usize, i: usize| Some(2 + ch * PER_CHANNEL + i);
        match self {
            Register::SystemTimeHi => Some(0),
            Register::SystemTimeLo => Some(1),
            Register::TsStatus(ch) => per_channel(ch, 0),
            Register::QdCounter(ch) => per_channel(ch, 1),
            Register::StampCount(ch, slot) => per_channel(ch, 2 + 3 * slot),
            Register::StampHi(ch, slot) => per_channel(ch, 3 + 3 * slot),
            Register::StampLo(ch, slot) => per_channel(ch, 4 + 3 * slot),
            _ => None,
        }
    }
}

/// Size of the frozen register file (see [`Register::frozen_index`]).
pub(crate) const FROZEN_LEN: usize = 2 + CHANNELS * (2 + 3 * STAMP_SLOTS);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_addresses_decode_to_their_registers() {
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
            assert_eq!(
                Register::decode(ch1_lo[slot]),
                Some((Register::StampLo(0, slot), Half::Base))
            );
            assert_eq!(
                Register::decode(ch2_counts[slot] + 1),
                Some((Register::StampCount(1, slot), Half::High))
            );
        }
        assert_eq!(
            Register::decode(0xB1),
            Some((Register::SkipDelay(0), Half::Base))
        );
        assert_eq!(Register::decode(0xA2), Some((Register::Freeze, Half::Base)));
        assert_eq!(
            Register::decode(0xA7),
            Some((Register::SystemTimeLo, Half::High))
        );
        assert_eq!(
            Register::decode(0x52),
            Some((Register::TriggerMode(1), Half::Base))
        );
    }

    #[test]
    fn gaps_and_word_register_high_halves_decode_to_nothing() {
        for addr in [0x00, 0x44, 0x53, 0x62, 0x72, 0xA3, 0xA8, 0xF0, 0xFFFF] {
            assert_eq!(Register::decode(addr), None, "address {addr:#x}");
        }
    }

    #[test]
    fn frozen_indices_are_distinct_and_in_range() {
        let mut seen = [false; FROZEN_LEN];
        for addr in 0..=0xFFu16 {
            if let Some((reg, Half::Base)) = Register::decode(addr) {
                if let Some(i) = reg.frozen_index() {
                    assert!(!seen[i], "index {i} used twice");
                    seen[i] = true;
                }
            }
        }
        assert!(seen.iter().all(|&s| s));
    }
}
