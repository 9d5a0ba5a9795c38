//! `[device]` and `[channels]`: which device, how its channels store transitions.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::device::{RegisterMap, VendorSymbols};

/// Which device the daemon drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// hw-sim in-process, in real time.
    #[default]
    Sim,
    /// hw-sim in-process on a virtual clock, back to back, deterministic.
    Virtual,
    /// The vendor library, loaded at start.
    Vendor,
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sim" => Ok(Backend::Sim),
            "virtual" => Ok(Backend::Virtual),
            "vendor" => Ok(Backend::Vendor),
            other => Err(format!("unknown backend {other:?} (expected sim, virtual or vendor)")),
        }
    }
}

/// How a channel stores transitions: the device's one storage-mode type.
pub use microgiant::StorageMode;

/// `[channels]`: which encoder is estimated, which is the reference, how they store.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelsSection {
    /// The estimated channel, 1 or 2.
    pub estimate: u8,
    /// The reference channel, 1 or 2, or 0 for none.
    pub reference: u8,
    /// Storage mode of the estimated channel.
    pub mode: StorageMode,
    /// Skip count or delay units.
    pub skip_delay: u16,
    /// Delay-mode resolution, seconds per delay unit.
    pub delay_resolution_s: f64,
    /// A count change larger than this in one cycle is a glitch.
    pub glitch_counts: u32,
    /// Counts per revolution of channel 1 (4 × lines), for recordings.
    pub ch1_counts_per_rev: u32,
    /// Counts per revolution of channel 2, for recordings.
    pub ch2_counts_per_rev: u32,
}

impl Default for ChannelsSection {
    fn default() -> Self {
        ChannelsSection {
            estimate: 1,
            reference: 2,
            mode: StorageMode::Normal,
            skip_delay: 0,
            delay_resolution_s: microgiant::DELAY_RESOLUTION_S,
            glitch_counts: 10_000,
            ch1_counts_per_rev: 400,
            ch2_counts_per_rev: 20_000,
        }
    }
}

/// `[device.vendor]`: the vendor library.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct VendorSection {
    /// Path of the vendor library (required with `backend = "vendor"`).
    pub library: Option<PathBuf>,
    /// Symbol names and status codes.
    pub symbols: VendorSymbols,
    /// Register map (default: the MicroGiant's).
    pub registers: RegisterMap,
}

/// `[device]`: the backend.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeviceSection {
    /// `sim`, `virtual` or `vendor`.
    pub backend: Backend,
    /// Simulated backends: an hw-sim scenario TOML for the world (default: constant
    /// velocities, 700 and 35 000 counts/s).
    pub scenario: Option<PathBuf>,
    /// Simulated backends: an hw-sim `DeviceConfig` TOML (clock, drift, faults).
    pub sim_device: Option<PathBuf>,
    /// Device errors: first reconnect attempt after this many cycles; doubles each failure.
    pub reconnect_initial_cycles: u32,
    /// Device errors: the longest back-off between attempts, cycles.
    pub reconnect_max_cycles: u32,
    /// The vendor library.
    pub vendor: VendorSection,
}

impl Default for DeviceSection {
    fn default() -> Self {
        DeviceSection {
            backend: Backend::Sim,
            scenario: None,
            sim_device: None,
            reconnect_initial_cycles: 1,
            reconnect_max_cycles: 1000,
            vendor: VendorSection::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn a_backend_is_named_in_lowercase() {
        assert_eq!("virtual".parse::<Backend>(), Ok(Backend::Virtual));
        assert_eq!("vendor".parse::<Backend>(), Ok(Backend::Vendor));
        let e = "Sim".parse::<Backend>().expect_err("case matters");
        assert!(e.contains("expected sim, virtual or vendor"), "{e}");
    }

    #[test]
    fn the_storage_mode_and_backend_parse_from_toml() {
        let text = "[device]\nbackend = \"virtual\"\n[channels]\nmode = \"skip\"\nskip_delay = 3\n";
        let c = Config::parse(text, "<test>").expect("valid");
        assert_eq!(c.device.backend, Backend::Virtual);
        assert_eq!(c.channels.mode, StorageMode::Skip);
        assert_eq!(c.channels.skip_delay, 3);
    }

    #[test]
    fn the_default_device_is_the_simulator_with_a_1_to_1000_cycle_back_off() {
        let d = DeviceSection::default();
        assert_eq!(d.backend, Backend::Sim);
        assert_eq!((d.reconnect_initial_cycles, d.reconnect_max_cycles), (1, 1000));
        assert!(d.vendor.library.is_none());
    }
}
