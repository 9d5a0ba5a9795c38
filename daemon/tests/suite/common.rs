//! Helpers shared by the daemon's tests.
#![allow(dead_code)]

use daemon::{
    Command, Config, LoopSettings, MemoryPublisher, Responder, ServoLoop, VirtualDevice,
    VirtualTimer, COMMAND_ENABLE,
};
use hw_sim::{DeviceConfig, Fault, FaultSchedule, FaultTrigger, MicroGiant, Plant, ScriptedPlant};

/// Loop settings of the default configuration on the virtual backend, with `extra` TOML.
pub fn settings(extra: &str) -> LoopSettings {
    let mut table: toml::Table = extra.parse().unwrap();
    let device = table.entry("device").or_insert_with(|| toml::Value::Table(toml::Table::new()));
    device.as_table_mut().unwrap().insert("backend".into(), "virtual".into());
    LoopSettings::from_config(&Config::parse(&table.to_string(), "<test>").unwrap())
}

/// A virtual device on `plant` with `faults`.
pub fn device(plant: Box<dyn Plant + Send>, faults: FaultSchedule) -> VirtualDevice {
    let config = DeviceConfig { faults, ..DeviceConfig::default() };
    VirtualDevice::virtual_clock(MicroGiant::new(config).unwrap(), plant)
}

/// Channel 1 at `v` counts/s, channel 2 at 50 × `v`.
pub fn constant(v: f64) -> Box<dyn Plant + Send> {
    Box::new(ScriptedPlant::constant_velocity([v, 50.0 * v]).unwrap())
}

/// An enabled command for `cycle`.
pub fn command(sequence: u64, cycle: u64, volts: f64) -> Command {
    Command { sequence, cycle_answered: cycle, volts, flags: COMMAND_ENABLE, _reserved: 0 }
}

/// A controller that answers every estimate with `volts(sample)`.
pub fn responder(
    mut volts: impl FnMut(&daemon::EstimateSample) -> Option<f64> + Send + 'static,
) -> Responder {
    let mut seq = 0;
    Box::new(move |s| {
        let v = volts(s)?;
        seq += 1;
        Some(command(seq, s.cycle, v))
    })
}

/// A loop on the virtual device.
pub fn virtual_loop(
    s: LoopSettings,
    dev: VirtualDevice,
    publisher: MemoryPublisher,
) -> ServoLoop<VirtualDevice, MemoryPublisher, VirtualTimer> {
    ServoLoop::new(s, dev, publisher, VirtualTimer::new()).unwrap()
}

/// A loop on the virtual device with channel 1 at `v` counts/s (channel 2 at 50 × `v`,
/// [`constant`]) and `faults`, under the default settings with `extra` TOML ([`settings`]).
pub fn constant_loop(
    v: f64,
    faults: FaultSchedule,
    extra: &str,
    publisher: MemoryPublisher,
) -> ServoLoop<VirtualDevice, MemoryPublisher, VirtualTimer> {
    virtual_loop(settings(extra), device(constant(v), faults), publisher)
}

/// [`constant_loop`] without faults, answered by `r` (a [`responder`]) through a publisher
/// keeping `capacity` samples.
pub fn controlled_loop(
    v: f64,
    extra: &str,
    capacity: usize,
    r: Responder,
) -> ServoLoop<VirtualDevice, MemoryPublisher, VirtualTimer> {
    constant_loop(v, FaultSchedule::none(), extra, MemoryPublisher::new(capacity).with_responder(r))
}

/// One count glitch on channel 1: `jump` counts at `start_s` for `duration_s`, `stamped`
/// (with a time stamp) or not.
pub fn glitch(start_s: f64, duration_s: f64, jump: i32, stamped: bool) -> FaultSchedule {
    FaultSchedule::none().with(
        FaultTrigger::Time { start_s, duration_s },
        Fault::Glitch { channel: 0, jump, stamped },
    )
}

/// The DAC voltage the simulated device outputs.
pub fn dac(servo: &ServoLoop<VirtualDevice, MemoryPublisher, VirtualTimer>) -> f64 {
    servo.device().bus().simulator().device().dac_volts(0)
}

/// The default configuration with every optional file set (to `x`), so that serializing it
/// gives every key but `analog.calibration`.
pub fn config_with_every_path() -> daemon::Config {
    let mut full = daemon::Config::default();
    full.device.scenario = Some("x".into());
    full.device.sim_device = Some("x".into());
    full.device.vendor.library = Some("x".into());
    full.model.path = Some("x".into());
    full.record.dir = Some("x".into());
    full
}
