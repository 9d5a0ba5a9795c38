//! The raw register snapshot of one freeze: what a logger records.

use core::mem::{align_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// How many (count, stamp) register pairs the device keeps per channel.
pub const STAMP_REGISTERS: usize = 5;
/// Encoder channels in a snapshot (1: the estimated one, 2: the reference).
pub const RAW_CHANNELS: usize = 2;
/// ADC inputs in a snapshot (unused ones read 0).
pub const ADC_INPUTS: usize = 4;

/// [`RawChannel::trigger_mode`]: every transition is stored.
pub const TRIGGER_NORMAL: u8 = 0;
/// [`RawChannel::trigger_mode`]: `skip_delay` transitions are skipped between stored ones.
pub const TRIGGER_SKIP: u8 = 1;
/// [`RawChannel::trigger_mode`]: after a stored transition none is stored for `skip_delay`
/// delay units.
pub const TRIGGER_DELAY: u8 = 2;

/// One (count, stamp) register pair exactly as read after the freeze.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("stampd::RawStampPair::v1")]
pub struct RawStampPair {
    /// The 32-bit count register (wrapping).
    pub count: u32,
    /// Zero.
    pub _reserved: u32,
    /// The 50-bit time-stamp register, device ticks (wrapping at 2^50).
    pub stamp: u64,
}

const _: () = assert!(size_of::<RawStampPair>() == 16);
const _: () = assert!(align_of::<RawStampPair>() == 8);

/// One encoder channel's frozen registers and what the daemon decoded from them.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("stampd::RawChannel::v1")]
pub struct RawChannel {
    /// The current count, unwrapped (the 32-bit counter's wraps removed).
    pub count: i64,
    /// The current counter register as read (32-bit, wrapping).
    pub counter_raw: u32,
    /// The time-stamp status word as read (bit 8: something stored since the previous
    /// freeze; bit 9: more than five stored, registers overflowed).
    pub status: u16,
    /// The skip / delay count register as read.
    pub skip_delay: u16,
    /// The five pairs as read, `pairs[0]` the newest.
    pub pairs: [RawStampPair; STAMP_REGISTERS],
    /// The trigger mode: [`TRIGGER_NORMAL`], [`TRIGGER_SKIP`] or [`TRIGGER_DELAY`].
    pub trigger_mode: u8,
    /// Transitions in `pairs` not seen in the previous snapshot (0..=5).
    pub new_transitions: u8,
    /// 1 when transitions were lost: more happened since the previous freeze than the
    /// registers keep.
    pub lost: u8,
    /// 1 when the channel is configured and was read this cycle; 0 otherwise (the other
    /// fields are then zero).
    pub enabled: u8,
    /// Zero.
    pub _reserved: [u8; 4],
}

const _: () = assert!(size_of::<RawChannel>() == 104);
const _: () = assert!(align_of::<RawChannel>() == 8);

/// Everything the daemon read at one freeze, published on [`Service::Raw`](crate::Service::Raw)
/// every cycle. Lossless for a logger that keeps up; a logger that falls behind sees a gap
/// in [`sequence`](Self::sequence).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("stampd::RawSnapshot::v1")]
pub struct RawSnapshot {
    /// Raw snapshots published by this daemon run, from 0, without gaps.
    pub sequence: u64,
    /// The servo cycle (as in [`EstimateSample::cycle`](crate::EstimateSample::cycle)).
    pub cycle: u64,
    /// Freeze time, device ticks, unwrapped.
    pub freeze_ticks: u64,
    /// The device's 50-bit system-time register at the freeze, as read.
    pub system_time_raw: u64,
    /// Host monotonic time of the freeze, ns.
    pub freeze_ns: u64,
    /// Channel 1 (estimated) and channel 2 (reference).
    pub channels: [RawChannel; RAW_CHANNELS],
    /// The voltage applied to the DAC in this cycle, V.
    pub dac_volts: f64,
    /// ADC inputs, raw 12-bit values as read (0 for inputs the device lacks).
    pub adc_raw: [u16; ADC_INPUTS],
    /// The daemon's flags of this cycle (the same `FLAG_*` bits as the estimate).
    pub flags: u32,
    /// Zero.
    pub _reserved: u32,
}

const _: () = assert!(size_of::<RawSnapshot>() == 272);
const _: () = assert!(align_of::<RawSnapshot>() == 8);
