//! Scenarios: a TOML file describing a whole simulated run (servo rate, duration, seed,
//! device settings, plant, command, encoders), `--set` overrides, and `hw-sim record`.

mod analog_files;
mod device_settings;
mod error;
mod overrides;
mod record;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::world::{
    max_edge_rate, Command, EncodersConfig, PlantConfig, World, WorldError, MAX_EDGE_RATE_HZ,
};

pub use device_settings::DeviceSettings;
pub use error::ScenarioError;
pub use record::{record, RecordError, RecordSummary};

/// Longest run a scenario may ask for, in servo cycles.
const MAX_CYCLES: f64 = 1e9;

/// A scenario file: everything `hw-sim record` needs to produce one recording.
///
/// See `hw-sim/README.md` for every key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name written to `meta.toml` (default: the file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Servo rate: freezes per second.
    pub servo_hz: f64,
    /// Length of the run, s.
    pub duration: f64,
    /// Seed of every random effect without a seed of its own.
    #[serde(default)]
    pub seed: u64,
    /// Device settings.
    #[serde(default)]
    pub device: DeviceSettings,
    /// DAC command (volts), evaluated at each freeze and held for the cycle.
    pub command: Option<Command>,
    /// The shaft's motion.
    pub plant: PlantConfig,
    /// The encoders.
    pub encoders: EncodersConfig,
}

impl Scenario {
    /// Reads the scenario file at `path` and applies the `KEY=VALUE` overrides in order.
    /// Every error names the file or the override, and the key.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Read { path: path.to_path_buf(), source })?;
        let mut s = Self::parse(&text, &path.display().to_string(), sets)?;
        if s.name.is_none() {
            s.name = path.file_stem().map(|n| n.to_string_lossy().into_owned());
        }
        Ok(s)
    }

    /// Parses scenario TOML `text`; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<Self, ScenarioError> {
        let parse_err = |e: toml::de::Error| ScenarioError::Parse {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        };
        // Straight from the text first, so file errors carry line numbers.
        let mut scenario: Scenario = toml::from_str(text).map_err(parse_err)?;
        if !sets.is_empty() {
            let table: toml::Table = text.parse().map_err(parse_err)?;
            scenario = with_overrides(&table, sets)?;
        }
        if sets.is_empty() {
            scenario.validate(origin)?;
        } else {
            scenario.validate(&format!("{origin} (with --set overrides)"))?;
        }
        Ok(scenario)
    }

    /// The scenario's name (empty when it has none).
    pub fn name(&self) -> &str {
        self.name.as_deref().unwrap_or("")
    }

    /// Number of servo cycles in the run: `floor(duration · servo_hz)`, at least 1.
    pub fn cycles(&self) -> u64 {
        // The small tolerance keeps 0.1 s at 10 kHz at 1000 cycles, not 999.
        ((self.duration * self.servo_hz * (1.0 + 1e-12)).floor() as u64).max(1)
    }

    /// Builds the world the scenario describes.
    pub fn world(&self) -> Result<World, WorldError> {
        World::new(&self.plant, &self.encoders, self.seed)
    }

    fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let invalid = |key: &str, reason: String| ScenarioError::Invalid {
            origin: origin.to_string(),
            key: key.to_string(),
            reason,
        };
        if !(self.servo_hz.is_finite() && self.servo_hz > 0.0 && self.servo_hz <= 1e6) {
            return Err(invalid("servo_hz", "must be in (0, 1e6] Hz".into()));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(invalid("duration", "must be > 0 s".into()));
        }
        if self.duration * self.servo_hz > MAX_CYCLES {
            return Err(invalid("duration", "more than 1e9 servo cycles".into()));
        }
        if let Some(c) = &self.command {
            c.validate("command").map_err(|e| invalid(e.key(), reason_of(&e)))?;
        }
        self.device.to_device_config(0).map_err(|(key, reason)| invalid(key, reason))?;
        self.world().map_err(|e| invalid(e.key(), reason_of(&e)))?;
        match max_edge_rate(&self.plant, &self.encoders, self.duration) {
            Some(rate) if rate.per_second <= MAX_EDGE_RATE_HZ => Ok(()),
            Some(rate) => Err(invalid(
                &rate.key,
                format!(
                    "{:.3e} transitions/s on {} within {} s; the simulated counter follows \
                     at most {MAX_EDGE_RATE_HZ:e}",
                    rate.per_second, rate.channel, self.duration
                ),
            )),
            None => Err(invalid("plant", "its speed is not finite".into())),
        }
    }
}

/// Applies every override to `table`, then reads the scenario from it. Overrides act
/// together (`--set command.kind=constant --set command.volts=1` replaces a sine command);
/// when the result is not a scenario, the blame goes to the first override that is wrong on
/// its own, else to all of them.
fn with_overrides(table: &toml::Table, sets: &[String]) -> Result<Scenario, ScenarioError> {
    let read = |t: toml::Table| -> Result<Scenario, String> {
        toml::Value::Table(t)
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string().trim_end().to_string())
    };
    let mut all = table.clone();
    for arg in sets {
        overrides::apply(&mut all, arg)
            .map_err(|message| ScenarioError::Set { arg: arg.clone(), message })?;
    }
    let message = match read(all) {
        Ok(scenario) => return Ok(scenario),
        Err(message) => message,
    };
    for arg in sets {
        let mut one = table.clone();
        if overrides::apply(&mut one, arg).is_ok() {
            if let Err(message) = read(one) {
                return Err(ScenarioError::Set { arg: arg.clone(), message });
            }
        }
    }
    Err(ScenarioError::Set { arg: sets.join(" --set "), message })
}

fn reason_of(e: &WorldError) -> String {
    match e {
        WorldError::Invalid { reason, .. } => reason.clone(),
    }
}
