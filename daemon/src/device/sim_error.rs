//! Why the simulated device could not be set up: the key or file at fault, and the
//! simulator's own error as the source.

use std::path::PathBuf;

use crate::excerpt::Excerpt;

/// Why the simulated device (its world or its settings) is unusable. Each variant names the
/// configuration key and file; the simulator's error, where there is one, is the source
/// (quoted text in it shortened).
#[derive(Debug, thiserror::Error)]
pub enum SimSetupError {
    /// The scenario file cannot be read, parsed or simulated.
    #[error("device.scenario {path:?}")]
    Scenario {
        /// The scenario file.
        path: PathBuf,
        /// The simulator's reason.
        #[source]
        source: Excerpt<hw_sim::ScenarioError>,
    },
    /// The scenario's world cannot be built from its values.
    #[error("device.scenario {path:?}")]
    World {
        /// The scenario file.
        path: PathBuf,
        /// The simulator's reason, naming the key.
        #[source]
        source: Excerpt<hw_sim::WorldError>,
    },
    /// The scenario's `[device]` settings are invalid.
    #[error("device.scenario {path:?}: {key}: {reason}")]
    ScenarioDevice {
        /// The scenario file.
        path: PathBuf,
        /// The scenario key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The scenario's world has no finite bound on its speed.
    #[error("device.scenario {path:?}: plant: its speed bound is not finite")]
    UnboundedSpeed {
        /// The scenario file.
        path: PathBuf,
    },
    /// The scenario's world generates more transitions per cycle than a cycle can take.
    #[error(
        "device.scenario {path:?}: `{key}`: {per_second:.3e} transitions/s on {channel} within \
         {horizon_s} s, {per_cycle:.0} per cycle at {rate_hz} Hz; at most {max_per_cycle} per cycle"
    )]
    TooFast {
        /// The scenario file.
        path: PathBuf,
        /// The scenario key that sets the speed.
        key: String,
        /// The encoder channel.
        channel: &'static str,
        /// Its largest transition rate, per second.
        per_second: f64,
        /// The same per servo cycle.
        per_cycle: f64,
        /// `loop.rate_hz`.
        rate_hz: f64,
        /// How long the bound holds, s.
        horizon_s: f64,
        /// The most a cycle may take.
        max_per_cycle: f64,
    },
    /// The `device.sim_device` file cannot be read.
    #[error("device.sim_device {}", path.display())]
    ReadDevice {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The `device.sim_device` file is not valid device settings.
    #[error("device.sim_device {}", path.display())]
    ParseDevice {
        /// The file.
        path: PathBuf,
        /// The TOML reader's reason, naming the key.
        #[source]
        source: Excerpt<toml::de::Error>,
    },
    /// The simulator refuses the device settings (from `device.sim_device`, the
    /// scenario, or the defaults).
    #[error("{origin}")]
    Device {
        /// Where the settings come from: `device.sim_device PATH`, `device.scenario
        /// "PATH"`, or `device` for the defaults.
        origin: String,
        /// The simulator's reason.
        #[source]
        source: hw_sim::ConfigError,
    },
    /// The default world (constant velocities) cannot be built.
    #[error("device: the default world")]
    DefaultWorld(#[source] hw_sim::ScriptError),
}
