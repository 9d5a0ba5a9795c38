//! One freeze's worth of registers, and how a channel is set up.

use estimator::{RawPair, TriggerMode, REGISTER_DEPTH};
use microgiant::StorageMode;

/// The registers of one channel after a freeze.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChannelSnapshot {
    /// Time-stamp status word.
    pub status: u16,
    /// Current quadrature counter, 32-bit wrapping.
    pub counter: u32,
    /// The (count, stamp) pairs, newest first.
    pub pairs: [RawPair; REGISTER_DEPTH],
}

/// Everything one freeze latched.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Snapshot {
    /// System time at the freeze, 50-bit ticks.
    pub system_time: u64,
    /// Channels 1 and 2.
    pub channels: [ChannelSnapshot; 2],
    /// ADC inputs 1 and 2, raw 12-bit codes sampled at the freeze (0 unless the device was
    /// asked to read them, [`Device::set_read_adc`](super::Device::set_read_adc)).
    pub adc: [u16; 2],
}

/// How one channel stores transitions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChannelSetup {
    /// Storage mode; the skip count or the delay (in delay-register units, not ticks) is
    /// carried in the variant.
    pub mode: TriggerMode,
    /// Delay-register units for [`TriggerMode::Delay`] (the estimator's variant holds ticks).
    pub delay_units: u16,
}

impl ChannelSetup {
    /// The device's storage mode and its skip / delay register value: the skip count
    /// (saturated to 16 bits) or the delay in delay-register units. The device's mode
    /// register and the raw snapshot both encode this one pair.
    pub fn storage(&self) -> (StorageMode, u16) {
        match self.mode {
            TriggerMode::Normal => (StorageMode::Normal, 0),
            TriggerMode::Skip(s) => (StorageMode::Skip, s.min(u32::from(u16::MAX)) as u16),
            TriggerMode::Delay(_) => (StorageMode::Delay, self.delay_units),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(mode: TriggerMode, delay_units: u16) -> ChannelSetup {
        ChannelSetup { mode, delay_units }
    }

    #[test]
    fn each_trigger_mode_has_its_storage_mode_and_count() {
        assert_eq!(setup(TriggerMode::Normal, 0).storage(), (StorageMode::Normal, 0));
        assert_eq!(setup(TriggerMode::Skip(3), 0).storage(), (StorageMode::Skip, 3));
        // The delay travels in register units, not in the estimator's ticks.
        assert_eq!(setup(TriggerMode::Delay(2000), 4).storage(), (StorageMode::Delay, 4));
    }

    #[test]
    fn a_skip_count_beyond_16_bits_saturates() {
        assert_eq!(setup(TriggerMode::Skip(100_000), 0).storage(), (StorageMode::Skip, u16::MAX));
    }
}
