//! What the loop publishes and what a controller sends back: plain `#[repr(C)]` values,
//! copied, never allocated.
//!
//! These mirror the shared-memory types of `shm-schema`; the IPC layer converts them
//! field by field, so the loop's own code does not depend on the transport.

use estimator::REGISTER_DEPTH;

/// Flags the daemon adds to the estimator's [`estimator::Flags`] in
/// [`EstimateSample::flags`]. The low 16 bits are the estimator's, the high 16 the daemon's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleFlags;

impl SampleFlags {
    /// The previous cycle missed its deadline (one or more deadlines were skipped).
    pub const OVERRUN: u32 = 1 << 16;
    /// Real-time scheduling (SCHED_FIFO, mlockall) was not obtained: best effort.
    pub const RT_NOT_OBTAINED: u32 = 1 << 17;
    /// The command watchdog tripped: no fresh command, the DAC is at 0 V.
    pub const WATCHDOG: u32 = 1 << 18;
    /// The device failed this cycle (read or write): the DAC is at 0 V, the estimate is
    /// the last good position with zero velocity.
    pub const DEVICE_ERROR: u32 = 1 << 19;
    /// An impossible count jump (a glitch) was seen on the estimated channel.
    pub const GLITCH: u32 = 1 << 20;
    /// The command was clamped to the output limit.
    pub const OUTPUT_CLAMPED: u32 = 1 << 21;
    /// The device reported more transitions than its five registers kept.
    pub const LOST_STAMPS: u32 = 1 << 22;
    /// No controller is attached: the DAC is held at 0 V.
    pub const NO_CONTROLLER: u32 = 1 << 23;
    /// The first cycle after a device reconnect: the estimator history was reset.
    pub const RECONNECTED: u32 = 1 << 24;
    /// The estimate is a prediction for the freeze time plus the configured horizon.
    pub const PREDICTED: u32 = 1 << 25;
    /// The daemon is shutting down; the DAC is at 0 V.
    pub const STOPPING: u32 = 1 << 26;
}

/// Bits of [`Command::flags`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommandFlags;

impl CommandFlags {
    /// Apply [`Command::volts`]; a command without it asks for 0 V.
    pub const ENABLE: u32 = 1 << 0;
    /// Go to 0 V now, whatever the other bits say.
    pub const ZERO: u32 = 1 << 1;
}

/// One cycle's estimate of the estimated channel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EstimateSample {
    /// Published samples so far, from 0, without gaps.
    pub sequence: u64,
    /// The cycle: index of the deadline this sample belongs to (gaps mean overruns).
    pub cycle: u64,
    /// Freeze time, device ticks, unwrapped.
    pub freeze_ticks: u64,
    /// Host monotonic time at the freeze, ns.
    pub freeze_ns: u64,
    /// Host monotonic time just before publishing, ns.
    pub publish_ns: u64,
    /// Position at freeze time + horizon, counts.
    pub position: f64,
    /// Velocity, counts/s.
    pub velocity: f64,
    /// Acceleration, counts/s².
    pub acceleration: f64,
    /// The estimated channel's count at the freeze, unwrapped.
    pub count: i64,
    /// The reference channel's count at the freeze, unwrapped (0 without one).
    pub reference_count: i64,
    /// RMS fit residual, counts.
    pub residual: f64,
    /// Time from the newest stamp to the freeze, ticks (`u64::MAX` when none).
    pub age_ticks: u64,
    /// Estimator flags (low 16 bits) and [`SampleFlags`] (high 16 bits).
    pub flags: u32,
    /// Stamps used by the fit.
    pub stamps_used: u8,
    /// Order of the fit.
    pub order: u8,
    /// Padding, zero.
    pub reserved: [u8; 2],
    /// Wake-up latency of this cycle: wake time − deadline, ns.
    pub wake_latency_ns: i64,
    /// The voltage applied to the DAC in this cycle.
    pub command_volts: f64,
    /// The cycle the applied command answered (`u64::MAX` when none).
    pub command_cycle: u64,
}

/// One (count, stamp) register pair as read.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawPair {
    /// 32-bit count register.
    pub count: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// 50-bit stamp.
    pub stamp: u64,
}

/// One channel's frozen registers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawChannel {
    /// Time-stamp status word.
    pub status: u16,
    /// Padding, zero.
    pub reserved: u16,
    /// Current 32-bit counter.
    pub counter: u32,
    /// The five pairs, newest first.
    pub pairs: [RawPair; REGISTER_DEPTH],
}

/// The raw registers of one freeze, for loggers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawSnapshot {
    /// Published raw snapshots so far, from 0, without gaps.
    pub sequence: u64,
    /// The cycle.
    pub cycle: u64,
    /// Host monotonic time at the freeze, ns.
    pub freeze_ns: u64,
    /// 50-bit system time at the freeze.
    pub system_time: u64,
    /// DAC voltage applied this cycle, as raw `f64` bits (keeps the type `Eq`).
    pub command_volts_bits: u64,
    /// [`SampleFlags`] of the cycle.
    pub flags: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// Channels 1 and 2.
    pub channels: [RawChannel; 2],
}

/// Loop statistics, every `stats_every` cycles.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Published statistics so far.
    pub sequence: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Deadlines missed.
    pub overruns: u64,
    /// Cycles with a device error.
    pub device_errors: u64,
    /// Successful reconnects.
    pub reconnects: u64,
    /// Cycles with the command watchdog tripped.
    pub watchdog_cycles: u64,
    /// Cycles with lost stamps.
    pub lost_stamp_cycles: u64,
    /// Glitches seen.
    pub glitches: u64,
    /// Wake-up latency, ns: minimum, median, 99th percentile, 99.9th, maximum.
    pub latency_ns: [u64; 5],
    /// Compute time of a cycle (wake to published), ns: median and maximum.
    pub compute_ns: [u64; 2],
    /// [`SampleFlags::RT_NOT_OBTAINED`] when running best-effort, else 0.
    pub flags: u32,
    /// Padding, zero.
    pub reserved: u32,
}

/// A controller's command.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// The controller's own sequence number.
    pub sequence: u64,
    /// The cycle of the estimate this command answers.
    pub cycle_answered: u64,
    /// Requested DAC voltage.
    pub volts: f64,
    /// [`CommandFlags`].
    pub flags: u32,
    /// Padding, zero.
    pub reserved: u32,
}
