//! The sections of the loop's timing and fit, the output, real time, IPC, the model, the
//! recording and the units.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// `[loop]`: timing of the servo loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopSection {
    /// Servo rate, Hz, 100 to 20 000.
    pub rate_hz: f64,
    /// Busy-wait this long before each deadline instead of sleeping through it, µs.
    pub spin_us: u32,
    /// Prediction horizon: estimate for the freeze time plus this, µs.
    pub horizon_us: f64,
    /// Publish statistics every this many cycles.
    pub stats_every: u32,
    /// Stop after this many cycles (0: run until SIGTERM).
    pub max_cycles: u64,
    /// Synchronous mode (virtual backend): wait for the controller's answer each cycle.
    pub sync: bool,
    /// Synchronous mode: longest wait for a command, ms.
    pub sync_timeout_ms: u32,
    /// Same-cycle command: after publishing a cycle's estimate the loop waits for the
    /// answer to it until the command deadline and writes it in the same cycle.
    pub same_cycle: bool,
    /// Same-cycle command: the command deadline, as a fraction of the period after the
    /// estimate's publication (0.01 to 0.5), never later than that fraction before the
    /// cycle's end.
    pub command_deadline: f64,
    /// Predict the estimate to the time the DAC is written (the horizon adds one period in
    /// the next-cycle mode, the command deadline in the same-cycle mode).
    pub horizon_to_dac: bool,
}

impl Default for LoopSection {
    fn default() -> Self {
        LoopSection {
            rate_hz: 1000.0,
            spin_us: 0,
            horizon_us: 0.0,
            stats_every: 1000,
            max_cycles: 0,
            sync: false,
            sync_timeout_ms: 100,
            same_cycle: false,
            command_deadline: 0.2,
            horizon_to_dac: false,
        }
    }
}

/// `[estimator]`: the time-stamp fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorSection {
    /// Choose order and window each cycle, up to `order` and `stamps` (the default).
    pub adaptive: bool,
    /// Polynomial order (adaptive: the highest).
    pub order: u8,
    /// Stamps in the fit window (≥ order + 1, ≤ 16; adaptive: the largest).
    pub stamps: u8,
    /// Device stamp clock, Hz.
    pub clock_hz: f64,
}

impl Default for EstimatorSection {
    fn default() -> Self {
        let fit = estimator::FitConfig::default();
        EstimatorSection {
            adaptive: fit.adaptive,
            order: fit.order,
            stamps: fit.stamps,
            clock_hz: fit.clock_hz,
        }
    }
}

/// `[output]`: the DAC.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSection {
    /// Commands are clamped to ±this, volts (0 < limit ≤ 10).
    pub limit_volts: f64,
    /// With a controller commanding, no fresh command for this many periods → 0 V.
    pub watchdog_cycles: u32,
    /// ... and for at least this long, ms: the watchdog's timeout is a time, the longer of
    /// the two (so a fast loop does not trip on an ordinary scheduling delay of the
    /// controller).
    pub watchdog_ms: f64,
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection { limit_volts: 10.0, watchdog_cycles: 3, watchdog_ms: 20.0 }
    }
}

/// `[realtime]`: scheduling and memory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RealtimeSection {
    /// Try to get SCHED_FIFO, memory locking and affinity.
    pub enabled: bool,
    /// SCHED_FIFO priority, 1 to 99.
    pub priority: u8,
    /// Pin the loop thread to this CPU (`-1`: no pinning).
    pub cpu: i32,
    /// Pin the relay thread (`stampd-relay`, one priority below the loop) to this CPU; `-1`:
    /// the loop's (`cpu`). On the loop's CPU the relay runs only while the loop sleeps and
    /// the loop's wake of it is a local one; on another CPU each wake is an
    /// inter-processor interrupt, which cost the loop 3-4 µs more per cycle on the
    /// development machine (README, "The loop's cycle cost at its period").
    pub relay_cpu: i32,
    /// Lock all memory (`mlockall`).
    pub lock_memory: bool,
    /// Touch this much stack before the loop starts, KiB.
    pub prefault_stack_kib: u32,
    /// Exit with an error when real-time scheduling is not obtained.
    pub require: bool,
}

impl Default for RealtimeSection {
    fn default() -> Self {
        RealtimeSection {
            enabled: true,
            priority: 80,
            cpu: -1,
            relay_cpu: -1,
            lock_memory: true,
            prefault_stack_kib: 256,
            require: false,
        }
    }
}

/// `[ipc]`: shared-memory services.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IpcSection {
    /// Service name prefix: services are `<prefix>/estimate`, `/raw`, `/stats`, `/command`.
    pub prefix: String,
    /// iceoryx2 root path (empty: iceoryx2's default).
    pub root: String,
}

impl Default for IpcSection {
    fn default() -> Self {
        IpcSection { prefix: shm_schema::DEFAULT_PREFIX.into(), root: String::new() }
    }
}

/// `[model]`: a stamp-lab model file (`stamp-lab-model/1`, `lab/MODEL.md`) whose
/// corrections the loop applies live.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSection {
    /// Path of the model file (none: the ideal model, stamps used as read). Read and
    /// converted at start (and by `--check-config`).
    pub path: Option<PathBuf>,
}

/// `[record]`: what the housekeeping thread writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct RecordSection {
    /// Write a `stampd-recording/1` of every cycle to this directory (none: no recording).
    pub dir: Option<PathBuf>,
}

/// `[units]`: the user's units, carried to clients (`<prefix>/units`); estimates, commands
/// and recordings stay in counts. `value = offset + counts * per_count`, as LinuxCNC's
/// `scale` (inverted: this is units per count).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnitsSection {
    /// The unit's name, 1 to 24 bytes (`"mm"`, `"deg"`).
    pub name: String,
    /// Units per count of the estimated channel (finite, not zero; negative reverses).
    pub per_count: f64,
    /// The value, in units, at count 0.
    pub offset: f64,
}

impl Default for UnitsSection {
    fn default() -> Self {
        UnitsSection { name: "counts".into(), per_count: 1.0, offset: 0.0 }
    }
}

impl UnitsSection {
    /// The units as the daemon publishes them; the error names the key.
    pub fn to_units(&self) -> Result<shm_schema::Units, (&'static str, String)> {
        if !(self.per_count.is_finite() && self.per_count != 0.0) {
            return Err((
                "units.per_count",
                format!("{} is not a finite, non-zero number", self.per_count),
            ));
        }
        if !self.offset.is_finite() {
            return Err(("units.offset", format!("{} is not finite", self.offset)));
        }
        shm_schema::Units::new(&self.name, self.per_count, self.offset)
            .map_err(|e| ("units.name", format!("`{}`: {e}", self.name)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_units_are_counts() {
        let u = UnitsSection::default().to_units().expect("valid");
        assert_eq!((u.per_count, u.offset), (1.0, 0.0));
    }

    #[test]
    fn bad_units_name_their_key() {
        let key = |u: UnitsSection| u.to_units().err().map(|(k, _)| k);
        let base = UnitsSection::default();
        let zero = UnitsSection { per_count: 0.0, ..base.clone() };
        let offset = UnitsSection { offset: f64::INFINITY, ..base.clone() };
        let name = UnitsSection { name: "a unit name longer than 24 bytes".into(), ..base };
        assert_eq!(key(zero), Some("units.per_count"));
        assert_eq!(key(offset), Some("units.offset"));
        assert_eq!(key(name), Some("units.name"));
    }

    #[test]
    fn the_estimator_section_defaults_to_the_estimators_fit() {
        let fit = estimator::FitConfig::default();
        let e = EstimatorSection::default();
        assert_eq!((e.order, e.stamps, e.clock_hz), (fit.order, fit.stamps, fit.clock_hz));
    }
}
