//! C ABI in the style of the TUeDACS/1 vendor library, over a simulator on the monotonic clock.
//!
//! The thesis's program (appendix C.1) calls these without a device handle: the library talks
//! to the one device it opened. So does this one: a process has at most one open simulated
//! device, shared by all threads (calls are serialised by a lock).
//!
//! ```c
//! typedef unsigned short UWORD;   /* 16 bits */
//! typedef unsigned int   ULONG;   /* 32 bits */
//! int tdOpen(void);                             /* open the simulated device       */
//! int tdClose(void);                            /* close it                        */
//! int tdPutWord(UWORD addr, UWORD value);       /* write a 16-bit register         */
//! int tdSetBitsWord(UWORD addr, UWORD mask);    /* OR mask into a 16-bit register  */
//! int tdGetWord(UWORD addr, UWORD *value);      /* read a 16-bit register / half   */
//! int tdGetLong(UWORD addr, ULONG *value);      /* read a 32-bit register          */
//! ```
//!
//! Every call returns a status (see [`td_status`]): `0` is success, negative values are
//! errors; on error the output is not written. Registers are those of
//! [`sim::register_map`]. The device's true time is `CLOCK_MONOTONIC` since `tdOpen`:
//! each call first advances the simulated world to "now". No call panics across the boundary:
//! an internal panic becomes [`td_status::TD_ERR_INTERNAL`].
//!
//! Configuration, read by `tdOpen`:
//! - `HW_SIM_SCENARIO`: path of a [`Scenario`](sim::Scenario) TOML: its plant and encoders
//!   become the simulated world, its `[device]` the device settings. The scenario's
//!   `[command]`, `servo_hz` and `duration` are not used: the host drives the DAC and the
//!   world runs until `tdClose`. Without it the plant turns channel 1 at a constant 700
//!   counts/s and channel 2 at 35 000 counts/s (a 100-line and a 5000-line encoder on one
//!   shaft, as in the thesis) and ignores the DAC.
//! - `HW_SIM_DEVICE`: path of a TOML file holding a whole [`DeviceConfig`](sim::DeviceConfig)
//!   (clock, drift, start tick, channel modes, fault schedule); it replaces the scenario's
//!   `[device]`. Default settings when neither gives them.
//!
//! Configuration errors are also reported on standard error, naming the variable and file.
//!
//! The simulator itself is the `hw-sim` library ([`sim`]); this crate is only its C face,
//! built as `libhw_sim.so` (`cargo build -p hw-sim-ffi`).

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, PoisonError};

use sim::{
    DeviceConfig, DeviceError, MicroGiant, MonotonicClock, Plant, Scenario, ScriptedPlant,
    Simulator,
};

/// Status codes returned by the C ABI (the `microgiant` crate's).
pub use microgiant::td_status;

use td_status::*;

/// Environment variable naming a scenario TOML (plant) for `tdOpen`.
pub const SCENARIO_ENV: &str = "HW_SIM_SCENARIO";
/// Environment variable naming a [`DeviceConfig`] TOML for `tdOpen`.
pub const DEVICE_ENV: &str = "HW_SIM_DEVICE";

type OpenSimulator = Simulator<Box<dyn Plant + Send>, MonotonicClock>;

static DEVICE: Mutex<Option<OpenSimulator>> = Mutex::new(None);

/// Why `tdOpen` could not build the simulator.
#[derive(Debug, thiserror::Error)]
enum OpenError {
    #[error("{var}={path:?}: cannot read: {source}")]
    Read { var: &'static str, path: PathBuf, source: std::io::Error },
    #[error("{var}={path:?}: invalid TOML for a device config: {source}")]
    Parse { var: &'static str, path: PathBuf, source: Box<toml::de::Error> },
    #[error("{var}={path:?}: {message}")]
    Invalid { var: &'static str, path: PathBuf, message: String },
}

/// The scenario named by [`SCENARIO_ENV`], if set.
fn scenario_from_env() -> Result<Option<(PathBuf, Scenario)>, OpenError> {
    let Some(path) = std::env::var_os(SCENARIO_ENV).map(PathBuf::from) else {
        return Ok(None);
    };
    match Scenario::load(&path, &[]) {
        Ok(scenario) => Ok(Some((path, scenario))),
        Err(e) => Err(OpenError::Invalid { var: SCENARIO_ENV, path, message: e.to_string() }),
    }
}

/// The plant `tdOpen` simulates: the scenario's world, or the default constant-velocity plant.
fn plant_from_env(
    scenario: Option<&(PathBuf, Scenario)>,
) -> Result<Box<dyn Plant + Send>, OpenError> {
    let Some((path, scenario)) = scenario else {
        return default_plant();
    };
    match scenario.world() {
        Ok(world) => Ok(Box::new(world)),
        Err(e) => Err(OpenError::Invalid {
            var: SCENARIO_ENV,
            path: path.clone(),
            message: e.to_string(),
        }),
    }
}

fn default_plant() -> Result<Box<dyn Plant + Send>, OpenError> {
    match ScriptedPlant::constant_velocity([700.0, 35_000.0]) {
        Ok(plant) => Ok(Box::new(plant)),
        Err(e) => Err(OpenError::Invalid {
            var: SCENARIO_ENV,
            path: PathBuf::new(),
            message: e.to_string(),
        }),
    }
}

/// The device settings `tdOpen` uses: [`DEVICE_ENV`]'s file, else the scenario's `[device]`,
/// else the defaults.
fn device_config_from_env(
    scenario: Option<&(PathBuf, Scenario)>,
) -> Result<DeviceConfig, OpenError> {
    let Some(path) = std::env::var_os(DEVICE_ENV).map(PathBuf::from) else {
        return match scenario {
            None => Ok(DeviceConfig::default()),
            Some((path, scenario)) => scenario.device.to_device_config(0).map_err(|(key, why)| {
                let message = format!("{key}: {why}");
                OpenError::Invalid { var: SCENARIO_ENV, path: path.clone(), message }
            }),
        };
    };
    let var = DEVICE_ENV;
    let text = std::fs::read_to_string(&path).map_err(|source| OpenError::Read {
        var,
        path: path.clone(),
        source,
    })?;
    let config: DeviceConfig = toml::from_str(&text).map_err(|e| OpenError::Parse {
        var,
        path: path.clone(),
        source: Box::new(e),
    })?;
    config.validate().map_err(|e| OpenError::Invalid { var, path, message: e.to_string() })?;
    Ok(config)
}

fn open_from_env() -> Result<OpenSimulator, OpenError> {
    let scenario = scenario_from_env()?;
    let config = device_config_from_env(scenario.as_ref())?;
    let plant = plant_from_env(scenario.as_ref())?;
    let device = MicroGiant::new(config).map_err(|e| OpenError::Invalid {
        var: DEVICE_ENV,
        path: PathBuf::new(),
        message: e.to_string(),
    })?;
    Ok(Simulator::new(device, plant, MonotonicClock::new()))
}

fn lock() -> MutexGuard<'static, Option<OpenSimulator>> {
    // A panic inside a call is caught and leaves the simulator usable; keep going.
    DEVICE.lock().unwrap_or_else(PoisonError::into_inner)
}

fn guarded(f: impl FnOnce() -> c_int) -> c_int {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(TD_ERR_INTERNAL)
}

fn with_open(f: impl FnOnce(&mut OpenSimulator) -> Result<(), DeviceError>) -> c_int {
    guarded(|| match lock().as_mut() {
        None => TD_ERR_NOT_OPEN,
        Some(sim) => f(sim).map_or_else(status_of, |()| TD_OK),
    })
}

/// Reads what `read` gives the open simulator into `*value`: `TD_ERR_NULL_POINTER` for a
/// null `value` (`read` then not called), else as [`with_open`].
///
/// # Safety
/// `value` must be null or valid for writing a `T`.
unsafe fn read_into<T>(
    value: *mut T,
    read: impl FnOnce(&mut OpenSimulator) -> Result<T, DeviceError>,
) -> c_int {
    if value.is_null() {
        return TD_ERR_NULL_POINTER;
    }
    with_open(|sim| {
        let v = read(sim)?;
        // SAFETY: non-null, and the caller promises it is valid for a write.
        unsafe { value.write_unaligned(v) };
        Ok(())
    })
}

fn status_of(error: DeviceError) -> c_int {
    match error {
        DeviceError::UnknownAddress { .. } | DeviceError::NoSuchChannel { .. } => {
            TD_ERR_UNKNOWN_ADDRESS
        }
        DeviceError::Misaligned { .. } => TD_ERR_MISALIGNED,
        DeviceError::ReadOnly { .. } | DeviceError::WriteOnly { .. } => TD_ERR_ACCESS,
        DeviceError::InvalidValue { .. } => TD_ERR_INVALID_VALUE,
        DeviceError::TransferFailed => TD_ERR_TRANSFER,
        DeviceError::Disconnected => TD_ERR_DISCONNECTED,
    }
}

/// Opens the simulated device (see the module docs for configuration). Returns `TD_OK`,
/// `TD_ERR_ALREADY_OPEN` or `TD_ERR_CONFIG`.
#[no_mangle]
pub extern "C" fn tdOpen() -> c_int {
    guarded(|| {
        let mut slot = lock();
        if slot.is_some() {
            return TD_ERR_ALREADY_OPEN;
        }
        match open_from_env() {
            Ok(sim) => {
                *slot = Some(sim);
                TD_OK
            }
            Err(e) => {
                eprintln!("hw-sim tdOpen: {e}");
                TD_ERR_CONFIG
            }
        }
    })
}

/// Closes the simulated device. Returns `TD_OK` or `TD_ERR_NOT_OPEN`.
#[no_mangle]
pub extern "C" fn tdClose() -> c_int {
    guarded(|| match lock().take() {
        Some(_) => TD_OK,
        None => TD_ERR_NOT_OPEN,
    })
}

/// Writes a 16-bit register.
#[no_mangle]
pub extern "C" fn tdPutWord(addr: u16, value: u16) -> c_int {
    with_open(|sim| sim.put_word(addr, value))
}

/// Sets bits `mask` in a 16-bit register.
#[no_mangle]
pub extern "C" fn tdSetBitsWord(addr: u16, mask: u16) -> c_int {
    with_open(|sim| sim.set_bits_word(addr, mask))
}

/// Reads a 16-bit register (or one half of a 32-bit one) into `*value`.
///
/// # Safety
/// `value` must be null or valid for writing a `u16`.
#[no_mangle]
pub unsafe extern "C" fn tdGetWord(addr: u16, value: *mut u16) -> c_int {
    // SAFETY: the caller's contract, which is `read_into`'s.
    unsafe { read_into(value, |sim| sim.get_word(addr)) }
}

/// Reads a 32-bit register (or a 16-bit one, zero-extended) into `*value`.
///
/// # Safety
/// `value` must be null or valid for writing a `u32`.
#[no_mangle]
pub unsafe extern "C" fn tdGetLong(addr: u16, value: *mut u32) -> c_int {
    // SAFETY: the caller's contract, which is `read_into`'s.
    unsafe { read_into(value, |sim| sim.get_long(addr)) }
}
