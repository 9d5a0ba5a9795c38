//! What the servo loop tells the housekeeping thread, through a bounded queue: plain
//! `Copy` values, so sending allocates nothing.

use crate::device::DeviceError;
use shm_schema::{EstimateSample, RawSnapshot, Stats};

/// The part of [`Stats`] the housekeeping thread logs (the whole is 648 bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StatsSummary {
    /// Cycles run.
    pub cycles: u64,
    /// Deadlines missed.
    pub overruns: u64,
    /// Cycles with a device error.
    pub device_errors: u64,
    /// Mean wake-up latency, ns.
    pub wake_latency_mean_ns: f64,
    /// Largest wake-up latency, ns.
    pub wake_latency_max_ns: i64,
}

impl From<&Stats> for StatsSummary {
    fn from(s: &Stats) -> Self {
        StatsSummary {
            cycles: s.cycles,
            overruns: s.overruns,
            device_errors: s.device_errors,
            wake_latency_mean_ns: s.wake_latency_mean_ns,
            wake_latency_max_ns: s.wake_latency_max_ns,
        }
    }
}

/// The data of one cycle, for file output (recordings).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRecord {
    /// The estimate published.
    pub sample: EstimateSample,
    /// The raw snapshot published with it (its registers, counts and ADC codes); `None` in a
    /// cycle without a device.
    pub raw: Option<RawSnapshot>,
    /// Simulated backends: true position of both disks at the freeze, counts.
    pub truth: Option<[f64; 2]>,
}

/// One event of the loop.
// Boxing the large cycle record would allocate in the loop: the queue's slots are sized for
// it instead, once, at start.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// The first sample was published (systemd READY=1).
    FirstPublished {
        /// Its cycle.
        cycle: u64,
    },
    /// Statistics were published.
    Stats(StatsSummary),
    /// The device failed; the DAC was set to 0 V.
    DeviceError {
        /// The cycle.
        cycle: u64,
        /// What failed.
        error: DeviceError,
    },
    /// A reconnect attempt failed; the next is after `backoff_cycles`.
    ReconnectFailed {
        /// The cycle.
        cycle: u64,
        /// Cycles until the next attempt.
        backoff_cycles: u32,
    },
    /// The device works again.
    Reconnected {
        /// The cycle.
        cycle: u64,
    },
    /// The command watchdog tripped: DAC at 0 V.
    WatchdogTripped {
        /// The cycle.
        cycle: u64,
    },
    /// Fresh commands again after a trip.
    WatchdogCleared {
        /// The cycle.
        cycle: u64,
    },
    /// Deadlines were missed.
    Overrun {
        /// The cycle that ran late.
        cycle: u64,
        /// Deadlines skipped.
        missed: u64,
    },
    /// A glitch was detected: the first cycle of an episode (later glitching cycles of the
    /// same episode send nothing).
    Glitch {
        /// The cycle.
        cycle: u64,
    },
    /// A glitch episode ended (a cycle without a glitch).
    GlitchEnded {
        /// The first cycle without one.
        cycle: u64,
        /// Cycles the episode lasted.
        cycles: u64,
    },
    /// The device's freeze time stopped advancing (a stuck system-time register): the first
    /// cycle of an episode.
    TimeStuck {
        /// The cycle.
        cycle: u64,
    },
    /// The freeze time advances again.
    TimeStuckEnded {
        /// The first cycle it advanced.
        cycle: u64,
        /// Cycles it stood still.
        cycles: u64,
    },
    /// An estimate was not finite and was replaced by the count (first of an episode).
    NotFinite {
        /// The cycle.
        cycle: u64,
    },
    /// One cycle's data, for file output.
    Cycle(CycleRecord),
}
