//! Construction-time settings of the simulated MicroGiant.

use serde::{Deserialize, Serialize};

use super::faults::FaultSchedule;
use crate::register_map::{CHANNELS, STAMP_BITS};

/// What a channel stores: the device's [`StorageMode`], one type with the daemon's.
///
/// The pattern starts with a stored transition: the first transition after power-on, after
/// enabling the channel, or after writing its trigger mode or skip / delay register is stored.
/// In delay mode the delay is counted on the stamp clock, `round(s × delay_resolution_s ×
/// clock_hz)` ticks, and a transition exactly that many ticks after the stored one is stored.
pub use microgiant::StorageMode;

/// Power-on settings of one time-stamping channel; the host may change them via registers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelConfig {
    /// Storage mode (trigger mode select register).
    pub mode: StorageMode,
    /// Skip / delay count `s`.
    pub skip_delay: u16,
    /// Time stamping enabled (status word bit 0). Default `true`: the simulated device stamps
    /// from power-on, so a recording works without any register set-up.
    pub enabled: bool,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        ChannelConfig { mode: StorageMode::Normal, skip_delay: 0, enabled: true }
    }
}

/// Construction-time settings of a [`MicroGiant`](crate::MicroGiant).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeviceConfig {
    /// Nominal stamp clock frequency, Hz (MicroGiant: 20 MHz, 50 ns a tick).
    pub clock_hz: f64,
    /// Stamp clock error against true time, parts per million (positive: the device clock
    /// runs fast).
    pub drift_ppm: f64,
    /// Stamp clock value at true time zero; below 2^50. Start near 2^50 to test the wrap.
    pub start_tick: u64,
    /// Delay-mode resolution, seconds per unit of the skip / delay register. Default 25 µs,
    /// as measured in the thesis (section 5.3.1); the user manual says 102.4 µs.
    pub delay_resolution_s: f64,
    /// Power-on settings of channel 1 and channel 2.
    pub channels: [ChannelConfig; CHANNELS],
    /// Faults to inject.
    pub faults: FaultSchedule,
    /// Capacity of the stored-transition tap (see
    /// [`MicroGiant::take_stored`](crate::MicroGiant::take_stored)); `0` disables it.
    pub tap_capacity: usize,
}

impl Default for DeviceConfig {
    fn default() -> Self {
        DeviceConfig {
            clock_hz: microgiant::CLOCK_HZ,
            drift_ppm: 0.0,
            start_tick: 0,
            delay_resolution_s: microgiant::DELAY_RESOLUTION_S,
            channels: [ChannelConfig::default(); CHANNELS],
            faults: FaultSchedule::default(),
            tap_capacity: 0,
        }
    }
}

/// A [`DeviceConfig`] or [`FaultSchedule`] that cannot describe a device.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// `clock_hz` is not a positive finite number.
    #[error("device config: clock_hz must be positive and finite, got {0}")]
    ClockHz(f64),
    /// `drift_ppm` is not finite or would stop or reverse the clock.
    #[error("device config: drift_ppm must be finite and above -1e6, got {0}")]
    Drift(f64),
    /// `start_tick` does not fit in 50 bits.
    #[error("device config: start_tick must be below 2^50, got {0}")]
    StartTick(u64),
    /// `delay_resolution_s` is not a positive finite number.
    #[error("device config: delay_resolution_s must be positive and finite, got {0}")]
    DelayResolution(f64),
    /// A scheduled fault is malformed; the message says which and why.
    #[error("device config: fault {index}: {reason}")]
    Fault {
        /// Position of the fault in the schedule.
        index: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
}

impl DeviceConfig {
    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.clock_hz.is_finite() && self.clock_hz > 0.0) {
            return Err(ConfigError::ClockHz(self.clock_hz));
        }
        if !(self.drift_ppm.is_finite() && self.drift_ppm > -1e6) {
            return Err(ConfigError::Drift(self.drift_ppm));
        }
        if self.start_tick >= 1 << STAMP_BITS {
            return Err(ConfigError::StartTick(self.start_tick));
        }
        if !(self.delay_resolution_s.is_finite() && self.delay_resolution_s > 0.0) {
            return Err(ConfigError::DelayResolution(self.delay_resolution_s));
        }
        self.faults.validate()
    }

    /// Stamp clock ticks per second of true time, drift included.
    pub fn ticks_per_s(&self) -> f64 {
        self.clock_hz * (1.0 + self.drift_ppm * 1e-6)
    }
}
