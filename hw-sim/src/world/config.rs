//! The world as a scenario describes it: `[plant]` and `[encoders]`.

use serde::{Deserialize, Serialize};

use super::dynamics::{LoadConfig, MotorConfig, ShaftConfig};
use super::encoder::EncoderConfig;
use super::profile::ProfileConfig;

/// How the shaft moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// A prescribed analytic motion (`plant.profile`); the DAC is ignored.
    Profile,
    /// Motor and shaft dynamics driven from the DAC (`plant.motor`, `plant.load`,
    /// `plant.shaft`).
    Dynamics,
}

/// `[plant]`: the motion of the shaft.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Prescribed profile or dynamics.
    pub kind: PlantKind,
    /// Integration (and, for profiles, turning-point search) step, s.
    #[serde(default = "default_step")]
    pub step: f64,
    /// The prescribed motion (with `kind = "profile"`).
    pub profile: Option<ProfileConfig>,
    /// Motor and amplifier (with `kind = "dynamics"`).
    pub motor: Option<MotorConfig>,
    /// Load inertia (optional; rigidly coupled unless `shaft` is given).
    pub load: Option<LoadConfig>,
    /// Compliant coupling with play between motor and load.
    pub shaft: Option<ShaftConfig>,
    /// Motor (and load) velocity at `t = 0`, rad/s (dynamics only).
    #[serde(default)]
    pub initial_velocity: f64,
}

fn default_step() -> f64 {
    10e-6
}

impl PlantConfig {
    /// A prescribed motion with the default step.
    pub fn profile(profile: ProfileConfig) -> Self {
        Self {
            kind: PlantKind::Profile,
            step: default_step(),
            profile: Some(profile),
            motor: None,
            load: None,
            shaft: None,
            initial_velocity: 0.0,
        }
    }
}

/// `[encoders]`: channel 1 (the one being estimated) and an optional reference channel 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncodersConfig {
    /// Channel 1.
    pub ch1: EncoderConfig,
    /// Channel 2, the reference (absent: no second encoder).
    pub ch2: Option<EncoderConfig>,
}
