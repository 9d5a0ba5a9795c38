//! One freeze's worth of registers, and how a channel is set up.

use estimator::{RawPair, TriggerMode, REGISTER_DEPTH};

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
