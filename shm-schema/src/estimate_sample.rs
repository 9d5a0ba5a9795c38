//! The per-cycle estimate: what a controller reads.

use core::mem::{align_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// Sentinel for "no cycle", in [`EstimateSample::command_cycle`].
pub const NO_CYCLE: u64 = u64::MAX;

/// Sentinel for "no stamp", in [`SampleQuality::age_ticks`].
pub const NO_AGE: u64 = u64::MAX;

/// How far an estimate can be trusted (the estimator's `Quality`, flags aside: those are in
/// [`EstimateSample::flags`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("stampd::SampleQuality::v1")]
pub struct SampleQuality {
    /// Root-mean-square fit residual at the stamps, counts (0 without a fit).
    pub residual: f64,
    /// Time from the newest stamp to the freeze, device ticks ([`NO_AGE`] when there is none).
    pub age_ticks: u64,
    /// Stamps the estimate used.
    pub stamps_used: u8,
    /// Polynomial order used (0 without a fit).
    pub order: u8,
    /// Zero.
    pub _reserved: [u8; 6],
}

const _: () = assert!(size_of::<SampleQuality>() == 24);
const _: () = assert!(align_of::<SampleQuality>() == 8);

/// One servo cycle's estimate of the estimated channel, published on
/// [`Service::Estimate`](crate::Service::Estimate) every cycle.
///
/// Times: `*_ticks` are device clock ticks (MicroGiant: 20 MHz), unwrapped; `*_ns` are host
/// `CLOCK_MONOTONIC` nanoseconds, comparable with the client's own monotonic clock.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("stampd::EstimateSample::v3")]
pub struct EstimateSample {
    /// Estimate samples published by this daemon run, from 0, without gaps: a gap seen by a
    /// client means the client lost samples.
    pub sequence: u64,
    /// The servo cycle: the index of the deadline this sample belongs to. It skips the
    /// deadlines of an overrun ([`FLAG_DEADLINE_MISSED`](crate::FLAG_DEADLINE_MISSED)).
    pub cycle: u64,
    /// Freeze time, device ticks, unwrapped.
    pub freeze_ticks: u64,
    /// Host monotonic time of the freeze, ns.
    pub freeze_ns: u64,
    /// Host monotonic time just before publishing, ns.
    pub publish_ns: u64,
    /// Position at the freeze (plus the horizon with [`FLAG_PREDICTED`](crate::FLAG_PREDICTED)),
    /// counts; count `c` is the cell centred on `c`.
    pub position: f64,
    /// Velocity, counts per second.
    pub velocity: f64,
    /// Acceleration, counts per second².
    pub acceleration: f64,
    /// The estimated channel's count at the freeze (channel 1), unwrapped.
    pub count: i64,
    /// The reference channel's count at the freeze (channel 2), unwrapped; meaningful only
    /// when [`reference_valid`](Self::reference_valid) is 1.
    pub reference_count: i64,
    /// Fit quality.
    pub quality: SampleQuality,
    /// Estimator bits (0..=15) and daemon bits (16..=31): the `FLAG_*` constants.
    pub flags: u32,
    /// 1 when [`reference_count`](Self::reference_count) holds a reference encoder's count.
    pub reference_valid: u8,
    /// Zero.
    pub _reserved: [u8; 3],
    /// Wake-up latency of this cycle (wake time − deadline), ns, as cyclictest measures it.
    pub wake_latency_ns: i64,
    /// The voltage on the DAC at this freeze (after clamping, 0 V when forced off): in the
    /// next-cycle command mode the command written just before this freeze, in the
    /// same-cycle mode the one written in the previous cycle, after its estimate.
    pub command_volts: f64,
    /// The cycle the command in [`command_volts`](Self::command_volts) answered ([`NO_CYCLE`]
    /// when none was applied).
    pub command_cycle: u64,
    /// High-resolution position from the analog sin/cos interpolator at the freeze, counts
    /// of channel 1 (count `c` the cell centred on `c`), corrected by the calibration table;
    /// with [`ANALOG_INVALID`](crate::ANALOG_INVALID) the centre of the counter's quarter
    /// line. 0 when [`analog_enabled`](Self::analog_enabled) is 0.
    pub analog_position: f64,
    /// The same before the calibration table (the rough position of the seed's eq. 4-1),
    /// counts.
    pub analog_rough: f64,
    /// What is wrong with the analog sample: the `ANALOG_*` constants.
    pub analog_flags: u32,
    /// 1 when the daemon runs the analog interpolator (`[analog]` in its configuration).
    pub analog_enabled: u8,
    /// Zero.
    pub _reserved_analog: [u8; 3],
    /// Host monotonic time the DAC was written with [`command_volts`](Self::command_volts),
    /// ns (0 when it was not written): the command round trip is this minus the
    /// [`publish_ns`](Self::publish_ns) of the estimate of
    /// [`command_cycle`](Self::command_cycle).
    pub command_ns: u64,
    /// Same-cycle command mode: an answer to this estimate that arrives before this host
    /// monotonic time, ns, is written to the DAC in this cycle; a later one in the next.
    /// 0 in the next-cycle mode (every answer is applied at the start of the next cycle).
    pub command_deadline_ns: u64,
}

const _: () = assert!(size_of::<EstimateSample>() == 176);
const _: () = assert!(align_of::<EstimateSample>() == 8);

impl EstimateSample {
    /// Whether every bit of `flag` (one or more `FLAG_*` constants or-ed) is set.
    pub const fn has(&self, flag: u32) -> bool {
        self.flags & flag == flag
    }
}
