//! `[device]`: how the simulated MicroGiant is set up for a scenario.

use serde::{Deserialize, Serialize};

use crate::device::{ChannelConfig, DeviceConfig, StorageMode};

/// The device settings a scenario may choose; everything else is the MicroGiant's default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeviceSettings {
    /// Stamp clock error, ppm (positive: the device clock runs fast).
    pub drift_ppm: f64,
    /// Stamp clock value at true time zero (below 2^50; near it to exercise the wrap).
    pub start_tick: u64,
    /// Delay-mode resolution, s per unit of `skip_delay`.
    pub delay_resolution_s: f64,
    /// Storage mode of channel 1.
    pub ch1: ChannelConfig,
    /// Storage mode of channel 2.
    pub ch2: ChannelConfig,
}

impl Default for DeviceSettings {
    fn default() -> Self {
        let d = DeviceConfig::default();
        Self {
            drift_ppm: d.drift_ppm,
            start_tick: d.start_tick,
            delay_resolution_s: d.delay_resolution_s,
            ch1: d.channels[0],
            ch2: d.channels[1],
        }
    }
}

impl DeviceSettings {
    /// The device configuration, with a stored-transition tap of `tap_capacity`; an invalid
    /// setting gives (its key, the reason).
    pub fn to_device_config(
        &self,
        tap_capacity: usize,
    ) -> Result<DeviceConfig, (&'static str, String)> {
        let config = DeviceConfig {
            drift_ppm: self.drift_ppm,
            start_tick: self.start_tick,
            delay_resolution_s: self.delay_resolution_s,
            channels: [self.ch1, self.ch2],
            tap_capacity,
            ..DeviceConfig::default()
        };
        config.validate().map_err(|e| {
            let key = match e {
                crate::device::ConfigError::Drift(_) => "device.drift_ppm",
                crate::device::ConfigError::StartTick(_) => "device.start_tick",
                crate::device::ConfigError::DelayResolution(_) => "device.delay_resolution_s",
                _ => "device",
            };
            (key, e.to_string())
        })?;
        Ok(config)
    }

    /// `meta.toml`'s `ch1.skip`: the transitions not stored between two stored ones, when
    /// that is a fixed number (`None` in delay mode).
    pub fn ch1_skip(&self) -> Option<u32> {
        match self.ch1.mode {
            StorageMode::Normal => Some(0),
            StorageMode::Skip => Some(u32::from(self.ch1.skip_delay)),
            StorageMode::Delay if self.ch1.skip_delay == 0 => Some(0),
            StorageMode::Delay => None,
        }
    }

    /// Whether the device stores every transition of channel 2.
    pub fn ch2_all_edges(&self) -> bool {
        self.ch2.mode == StorageMode::Normal || self.ch2.skip_delay == 0
    }
}
