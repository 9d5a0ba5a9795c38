//! The MicroGiant's register map (the `microgiant` crate, re-exported under the path the
//! simulator's modules and tests use) and the simulator's decoding of an address into the
//! register it names.

pub use microgiant::{
    stamp_count, stamp_hi, stamp_lo, ADC_IN, ADC_MAX, ANALOG_CHANNELS, CHANNELS, DAC_FULL_SCALE_V,
    DAC_OUT, FREEZE, MODE_DELAY, MODE_NORMAL, MODE_SKIP, QD_COUNTER, SKIP_DELAY, STAMP_BITS,
    STAMP_MASK, STAMP_SLOTS, STATUS_ENABLE, STATUS_NEW, STATUS_OVERRUN, STATUS_WRITABLE,
    SYSTEM_TIME_HI, SYSTEM_TIME_LO, TRIGGER_MODE, TS_STATUS,
};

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
    fn every_stamp_address_of_the_map_decodes_to_its_register() {
        // The addresses are microgiant's (its tests pin them to the thesis' appendix C).
        for ch in 0..CHANNELS {
            for slot in 0..STAMP_SLOTS {
                for (addr, reg) in [
                    (stamp_count(ch, slot), Register::StampCount(ch, slot)),
                    (stamp_hi(ch, slot), Register::StampHi(ch, slot)),
                    (stamp_lo(ch, slot), Register::StampLo(ch, slot)),
                ] {
                    assert_eq!(Register::decode(addr), Some((reg, Half::Base)), "{addr:#x}");
                    assert_eq!(Register::decode(addr + 1), Some((reg, Half::High)), "{addr:#x}");
                }
            }
        }
        assert_eq!(Register::decode(0xB1), Some((Register::SkipDelay(0), Half::Base)));
        assert_eq!(Register::decode(0xA2), Some((Register::Freeze, Half::Base)));
        assert_eq!(Register::decode(0xA7), Some((Register::SystemTimeLo, Half::High)));
        assert_eq!(Register::decode(0x52), Some((Register::TriggerMode(1), Half::Base)));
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
