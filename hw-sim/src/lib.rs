//! hw-sim: a deterministic, register-level simulation of the TUeDACS/1 MicroGiant and the
//! motor, shaft and encoders behind it.
//!
//! # The device
//!
//! [`MicroGiant`] is the data-acquisition device at register level: two encoder channels with a
//! 32-bit counter and five (count, 50-bit stamp) registers each, skip and delay storage modes,
//! the freeze register that latches everything at once, DAC outputs and ADC inputs, and faults
//! injected on a [`FaultSchedule`]. [`register_map`] lists the addresses. A [`Simulator`] wires
//! it to a [`Plant`] under a [`Clock`]; the C ABI (`tdOpen`, `tdPutWord`, `tdGetLong`, ...)
//! exposes a simulator on the monotonic clock from `libhw_sim.so`, in place of the vendor
//! library: that is the package `hw-sim-ffi` (`hw-sim/ffi`).
//!
//! ```
//! use hw_sim::{register_map as reg, DeviceConfig, MicroGiant, ScriptedPlant, Simulator,
//!     VirtualClock};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Channel 1 turns at 1000 counts/s: transitions at 0.5 ms, 1.5 ms, 2.5 ms, ...
//! let plant = ScriptedPlant::constant_velocity([1000.0, 0.0])?;
//! let device = MicroGiant::new(DeviceConfig::default())?;
//! let mut sim = Simulator::new(device, plant, VirtualClock::new());
//! sim.advance_to(0.004);
//! sim.put_word(reg::FREEZE, 1)?;
//! assert_eq!(sim.get_long(reg::stamp_count(0, 0))?, 4); // newest stored count
//! assert_eq!(sim.get_long(reg::stamp_lo(0, 0))?, 70_000); // 3.5 ms at 20 MHz
//! assert_eq!(sim.get_long(reg::SYSTEM_TIME_LO)?, 80_000); // 4 ms
//! # Ok(())
//! # }
//! ```
//!
//! # The world
//!
//! [`World`] is the physical side, a [`Plant`]: a prescribed motion ([`ProfileConfig`]:
//! `x = v t + A sin 2πft`, ramps, segments, chirps) or a DC motor driven from the DAC through
//! a current amplifier, with friction, cogging and a two-inertia shaft with torsion and play
//! ([`MotorConfig`], [`LoadConfig`], [`ShaftConfig`]); two encoders ([`EncoderConfig`]) on
//! either end, each with optional eccentricity, line errors, quadrature phase and duty-cycle
//! errors and edge jitter. Every transition is timed by root-finding, never by sampling.
//! Channel 1's encoder may have an analog sin/cos output ([`Analog`]): offsets, amplitude
//! mismatch, phase error, harmonics and per-track noise, sampled by the two 12-bit ADCs at
//! every freeze, with its comparators driving channel 1's counter.
//!
//! ```
//! use hw_sim::{EncoderConfig, EncodersConfig, Mount, Plant, PlantConfig, ProfileConfig, World};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // 1000 counts/s on a 100-line (400 counts/rev) encoder.
//! let motion = PlantConfig::profile(ProfileConfig {
//!     velocity: 1000.0 * std::f64::consts::TAU / 400.0,
//!     ..ProfileConfig::default()
//! });
//! let encoders = EncodersConfig { ch1: EncoderConfig::ideal(100, Mount::Motor), ch2: None };
//! let mut world = World::new(&motion, &encoders, 0)?;
//! let mut edges = Vec::new();
//! world.advance(0.004, 0.0, &mut |e| edges.push(e));
//! assert_eq!(edges.len(), 4); // at 0.5, 1.5, 2.5 and 3.5 ms
//! assert!((edges[3].time_s - 3.5e-3).abs() < 1e-12);
//! assert_eq!(world.counts()[0], 4);
//! # Ok(())
//! # }
//! ```
//!
//! # Scenarios and recordings
//!
//! A [`Scenario`] is a TOML file describing a whole run (servo rate, duration, seed, device
//! settings, plant, DAC command, encoders; every key in `hw-sim/README.md`), with `--set`
//! style overrides; [`record`] runs it on the virtual clock and writes a `stampd-recording/1`
//! recording with the simulator's truth beside it, as `hw-sim record` does.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let text = r#"
//! servo_hz = 1000.0
//! duration = 0.01
//! [plant]
//! kind = "profile"
//! [plant.profile]
//! velocity = 20.0
//! [encoders.ch1]
//! lines = 100
//! mount = "motor"
//! "#;
//! let sets = ["encoders.ch1.eccentricity.amplitude=0.1".to_string()];
//! let scenario = hw_sim::Scenario::parse(text, "example", &sets)?;
//! let tmp = tempfile::tempdir()?;
//! let summary = hw_sim::record(&scenario, &tmp.path().join("rec"), &mut |_, _| {})?;
//! assert_eq!(summary.cycles, 10);
//! let rec = recording::Recording::read(&summary.dir)?;
//! assert_eq!(rec.meta.ch1.counts_per_rev, 400);
//! # Ok(())
//! # }
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod clock;
mod device;
mod plant;
pub mod register_map;
mod scenario;
mod simulator;
mod world;

pub use clock::{Clock, MonotonicClock, VirtualClock};
pub use device::{
    ChannelConfig, ConfigError, DeviceConfig, DeviceError, Fault, FaultSchedule, FaultTrigger,
    MicroGiant, ScheduledFault, ScriptError, ScriptedPlant, StorageMode, StoredTransition,
    TapOverflow,
};
pub use plant::{Edge, Plant};
pub use scenario::{record, DeviceSettings, RecordError, RecordSummary, Scenario, ScenarioError};
pub use simulator::Simulator;
pub use world::{
    max_edge_rate, Analog, Chirp, Cogging, Command, Eccentricity, EdgeRate, EdgeTruth,
    EncoderConfig, EncodersConfig, Jitter, LineErrors, LoadConfig, MotorConfig, Mount, PlantConfig,
    PlantKind, ProfileConfig, Quadrature, SegmentConfig, ShaftConfig, SineTerm, World, WorldError,
    MAX_EDGE_RATE_HZ, MIN_STEP_S,
};
