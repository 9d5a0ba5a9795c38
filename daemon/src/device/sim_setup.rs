//! The simulated device's set-up, checked at the start: its world (a scenario, or the
//! default constant velocities) and its settings (`device.sim_device`), within the bounds
//! the loop can run. Part of the sim backend: with `device/sim.rs` the only place the
//! daemon's library names hw-sim.

use hw_sim::{DeviceConfig, MicroGiant, Plant, Scenario, ScriptedPlant};

use super::{Device, SimDevice, SimSetupError, VirtualDevice};
use crate::config::Config;
use crate::excerpt::Excerpt;
use crate::preflight::{check_file, invalid};
use crate::runner::RunError;

/// Largest stored-transition tap of a simulated device (`tap_capacity` in
/// `device.sim_device`), transitions. The daemon never reads the tap; it exists for
/// `hw-sim record`, and each entry costs 24 bytes.
pub const MAX_TAP_CAPACITY: usize = 1 << 20;
/// Most encoder transitions a simulated world may generate in one servo cycle: the
/// simulator's work per cycle grows with them (each is a root solve, then a stamp), and its
/// transition queue holds 4096 before it would grow.
pub const MAX_EDGES_PER_CYCLE: f64 = 1024.0;
/// How long the daemon's bound of a simulated world's speed holds, s: a ramp, or a motor
/// without friction, keeps speeding up; an hour covers any bench run.
pub const WORLD_HORIZON_S: f64 = 3600.0;

/// Largest simulated clock error, ppm: a crystal is within ±100; the simulator's tick
/// arithmetic overflows far beyond (found by `tests/config_fuzz.rs` at 1e300 ppm).
pub const MAX_SIM_DRIFT_PPM: f64 = 1e4;

/// A simulated MicroGiant built from checked settings, and the world it measures; its
/// clock not started.
pub struct SimRecipe {
    device: Box<MicroGiant>,
    plant: Box<dyn Plant + Send>,
}

impl SimRecipe {
    /// The simulated device `config` describes, every setting checked.
    pub(crate) fn prepare(config: &Config) -> Result<SimRecipe, RunError> {
        let (plant, device_config) = plant_and_device(config)?;
        if device_config.tap_capacity > MAX_TAP_CAPACITY {
            return Err(invalid(
                "device.sim_device",
                format!(
                    "tap_capacity: {} is more than {MAX_TAP_CAPACITY} transitions",
                    device_config.tap_capacity
                ),
            ));
        }
        check_sim_clock(&device_config)?;
        let device = MicroGiant::new(device_config)
            .map_err(|source| SimSetupError::Device { origin: settings_origin(config), source })?;
        Ok(SimRecipe { device: Box::new(device), plant })
    }

    /// The device, its clock starting now: on the virtual clock, or in real time.
    pub(crate) fn open(self, virtual_clock: bool) -> Box<dyn Device> {
        if virtual_clock {
            Box::new(VirtualDevice::virtual_clock(*self.device, self.plant))
        } else {
            Box::new(SimDevice::sim(*self.device, self.plant))
        }
    }
}

/// The simulated stamp clock is plausible (hw-sim checks only that it is positive).
fn check_sim_clock(d: &DeviceConfig) -> Result<(), RunError> {
    let range = crate::config::CLOCK_HZ_RANGE;
    if !(d.clock_hz.is_finite() && range.contains(&d.clock_hz)) {
        return Err(invalid(
            "device.sim_device",
            format!(
                "clock_hz: {:e} Hz is not a plausible stamp clock ({:e} to {:e} Hz)",
                d.clock_hz,
                range.start(),
                range.end()
            ),
        ));
    }
    if !(d.drift_ppm.is_finite() && d.drift_ppm.abs() <= MAX_SIM_DRIFT_PPM) {
        return Err(invalid(
            "device.sim_device",
            format!("drift_ppm: {:e} is beyond ±{MAX_SIM_DRIFT_PPM:e} ppm", d.drift_ppm),
        ));
    }
    Ok(())
}

/// Where the simulated device's settings come from, as its errors name it.
fn settings_origin(config: &Config) -> String {
    match (&config.device.sim_device, &config.device.scenario) {
        (Some(path), _) => format!("device.sim_device {}", path.display()),
        (None, Some(path)) => format!("device.scenario {path:?}"),
        (None, None) => "device".to_string(),
    }
}

/// The scenario's world generates a bounded number of transitions per servo cycle (within
/// [`WORLD_HORIZON_S`]): an absurd speed would make the first cycle never end.
fn check_edge_rate(
    config: &Config,
    path: &std::path::Path,
    scenario: &Scenario,
) -> Result<(), SimSetupError> {
    let path = path.to_path_buf();
    let Some(rate) = hw_sim::max_edge_rate(&scenario.plant, &scenario.encoders, WORLD_HORIZON_S)
    else {
        return Err(SimSetupError::UnboundedSpeed { path });
    };
    let rate_hz = config.servo.rate_hz;
    let per_cycle = rate.per_second / rate_hz;
    if rate.per_second <= hw_sim::MAX_EDGE_RATE_HZ && per_cycle <= MAX_EDGES_PER_CYCLE {
        return Ok(());
    }
    Err(SimSetupError::TooFast {
        path,
        key: rate.key,
        channel: rate.channel,
        per_second: rate.per_second,
        per_cycle,
        rate_hz,
        horizon_s: WORLD_HORIZON_S,
        max_per_cycle: MAX_EDGES_PER_CYCLE,
    })
}

/// The world and the device settings of a scenario file.
fn scenario_world(
    config: &Config,
    path: &std::path::Path,
) -> Result<(Box<dyn Plant + Send>, DeviceConfig), RunError> {
    check_file("device.scenario", path)?;
    let at = || path.to_path_buf();
    let scenario = Scenario::load(path, &[])
        .map_err(|e| SimSetupError::Scenario { path: at(), source: Excerpt(e) })?;
    let world =
        scenario.world().map_err(|e| SimSetupError::World { path: at(), source: Excerpt(e) })?;
    check_edge_rate(config, path, &scenario)?;
    let device = scenario
        .device
        .to_device_config(0)
        .map_err(|(key, reason)| SimSetupError::ScenarioDevice { path: at(), key, reason })?;
    Ok((Box::new(world), device))
}

/// The device settings of a `device.sim_device` file.
fn device_file(path: &std::path::Path) -> Result<DeviceConfig, RunError> {
    check_file("device.sim_device", path)?;
    let text = std::fs::read_to_string(path)
        .map_err(|source| SimSetupError::ReadDevice { path: path.to_path_buf(), source })?;
    let device = toml::from_str(&text)
        .map_err(|e| SimSetupError::ParseDevice { path: path.to_path_buf(), source: Excerpt(e) })?;
    Ok(device)
}

fn plant_and_device(config: &Config) -> Result<(Box<dyn Plant + Send>, DeviceConfig), RunError> {
    let d = &config.device;
    let (plant, mut device): (Box<dyn Plant + Send>, DeviceConfig) = match &d.scenario {
        Some(path) => scenario_world(config, path)?,
        None => {
            let plant = ScriptedPlant::constant_velocity([700.0, 35_000.0])
                .map_err(SimSetupError::DefaultWorld)?;
            (Box::new(plant), DeviceConfig::default())
        }
    };
    if let Some(path) = &d.sim_device {
        device = device_file(path)?;
    }
    Ok((plant, device))
}
