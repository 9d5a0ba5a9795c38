//! # daemon: `stampd`, the servo-loop daemon
//!
//! Polls a MicroGiant (real, through the vendor library, or simulated by hw-sim) at the
//! servo rate, freezes its clock, reads the last five time stamps per channel, fits them
//! with the [`estimator`] and publishes position, velocity and acceleration every cycle;
//! takes the controller's command and applies it to the DAC, safely.
//!
//! - [`Config`]: the one TOML file, validated with errors naming key and reason.
//! - [`Device`]: the device trait; backends `sim` ([`SimDevice`]), `virtual`
//!   ([`VirtualDevice`], deterministic, back to back) and `vendor` ([`VendorDevice`]).
//! - [`ServoLoop`]: the allocation-free cycle, over a [`Publisher`] and a [`Timer`].
//! - [`realtime`], [`sd_notify`], [`safety`]: SCHED_FIFO and memory locking, the systemd
//!   protocol, signals.
//!
//! ## Example
//! Ten cycles on the virtual device, with the in-memory publisher:
//! ```
//! use daemon::{Config, LoopSettings, MemoryPublisher, ServoLoop, VirtualDevice, VirtualTimer};
//! use hw_sim::{DeviceConfig, MicroGiant, ScriptedPlant};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let config = Config::parse("[device]\nbackend = \"virtual\"\n", "<example>")?;
//! let plant = ScriptedPlant::constant_velocity([1000.0, 0.0])?;
//! let device = VirtualDevice::virtual_clock(MicroGiant::new(DeviceConfig::default())?, Box::new(plant));
//! let mut servo = ServoLoop::new(
//!     LoopSettings::from_config(&config),
//!     device,
//!     MemoryPublisher::new(16),
//!     VirtualTimer::new(),
//! )?;
//! for _ in 0..10 {
//!     servo.run_cycle();
//! }
//! let last = servo.publisher().estimates().last().copied().unwrap_or_default();
//! assert_eq!(last.cycle, 9);
//! // 1000 counts/s: at 9 ms the shaft is at 9 counts.
//! assert!((last.position - 9.0).abs() < 0.01);
//! # Ok(())
//! # }
//! ```

pub mod config;
mod device;
mod events;
mod histogram;
mod housekeeping;
pub mod ipc;
mod ipc_publisher;
mod model;
mod publisher;
pub mod realtime;
mod recorder;
mod runner;
pub mod safety;
mod samples;
pub mod sd_notify;
mod servo_loop;
mod timer;

pub use config::{Backend, Config, ConfigError};
pub use device::{
    BoxedPlant, ChannelRegisters, ChannelSetup, ChannelSnapshot, Device, DeviceError, RegisterBus,
    RegisterDevice, RegisterMap, SimBus, SimDevice, Snapshot, VendorBus, VendorDevice,
    VendorLoadError, VendorSymbols, VirtualDevice, VirtualTime,
};
pub use events::{CycleRecord, Event, StatsSummary};
pub use histogram::LatencyHistogram;
pub use housekeeping::{Housekeeping, HousekeepingSetup, HousekeepingSummary};
pub use ipc_publisher::ipc_config;
pub use model::{ModelError, StampModel, MODEL_FORMAT};
pub use publisher::{MemoryPublisher, PublishError, Publisher, Responder};
pub use recorder::Recorder;
pub use runner::{check_config, load_model, open_device, run, RunError, RunSummary, EVENT_QUEUE};
pub use samples::{
    Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality, Stats,
    COMMAND_ENABLE, COMMAND_ZERO, FLAG_DEADLINE_MISSED, FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED,
    FLAG_GLITCH, FLAG_LOST_STAMPS, FLAG_NO_CONTROLLER, FLAG_OUTPUT_CLAMPED, FLAG_PREDICTED,
    FLAG_RT_NOT_OBTAINED, FLAG_STOPPING, FLAG_WATCHDOG_TRIPPED, NO_AGE, NO_CYCLE,
};
pub use servo_loop::{Counters, CycleOutcome, LoopError, LoopSettings, ServoLoop};
pub use timer::{monotonic_ns, MonotonicTimer, Timer, VirtualTimer};
