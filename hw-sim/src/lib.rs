//! hw-sim: a deterministic, register-level simulation of the TUeDACS/1 MicroGiant and the
//! motor, shaft and encoders behind it (work in progress).
//!
//! # The device
//!
//! [`MicroGiant`] is the data-acquisition device at register level: two encoder channels with a
//! 32-bit counter and five (count, 50-bit stamp) registers each, skip and delay storage modes,
//! the freeze register that latches everything at once, DAC outputs and ADC inputs, and faults
//! injected on a [`FaultSchedule`]. [`register_map`] lists the addresses. A [`Simulator`] wires
//! it to a [`Plant`] under a [`Clock`]; the C ABI (`tdOpen`, `tdPutWord`, `tdGetLong`, ...,
//! see [`td_status`]) exposes a simulator on the monotonic clock from the `cdylib`, in place of
//! the vendor library.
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

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod clock;
mod device;
mod ffi;
mod plant;
pub mod register_map;
mod scenario;
mod simulator;
mod world;

pub use clock::{Clock, MonotonicClock, VirtualClock};
pub use device::{
    ChannelConfig, ConfigError, DeviceConfig, DeviceError, Fault, FaultSchedule, FaultTrigger,
    MicroGiant, ScheduledFault, ScriptError, ScriptedPlant, StoredTransition, TapOverflow,
    TriggerMode,
};
pub use ffi::{td_status, DEVICE_ENV, SCENARIO_ENV};
pub use plant::{Edge, Plant};
pub use scenario::{record, DeviceSettings, RecordError, RecordSummary, Scenario, ScenarioError};
pub use simulator::Simulator;
pub use world::{
    Analog, Chirp, Cogging, Command, Eccentricity, EdgeTruth, EncoderConfig, EncodersConfig,
    Jitter, LineErrors, LoadConfig, MotorConfig, Mount, PlantConfig, PlantKind, ProfileConfig,
    Quadrature, SegmentConfig, ShaftConfig, SineTerm, World, WorldError,
};
