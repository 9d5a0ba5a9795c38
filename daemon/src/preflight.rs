//! The start's checks, in one function: [`preflight`] is what `stampd --check-config` runs
//! and what the start runs before it opens the device, so the two cannot disagree. It does
//! everything short of opening the real device: reads and checks the scenario, the
//! simulated device's settings, the model and the calibration table; loads the vendor
//! library and resolves its symbols; checks the iceoryx2 names and paths, the CPU against
//! the machine, the recording directory, and the sizes of everything it allocates.

use std::path::Path;

use estimator::{AnalogInterpolator, TimeStampEstimator};

use crate::config::{Backend, Config};
use crate::device::{Device, RegisterMap, SimRecipe, VendorBus, VendorDevice};
use crate::excerpt::shorten;
use crate::model::LiveModel;
use crate::runner::RunError;
use crate::servo_loop::{LoopError, LoopSettings};
use ipc::IpcSetupError;

/// Largest input file the daemon reads (configuration, scenario, device settings, model,
/// calibration table), bytes: each is a few KiB; anything near this is not one of them.
pub const MAX_INPUT_BYTES: u64 = 4 << 20;

/// What the start needs, checked: the model, the analog interpolator and the device, not
/// yet opened.
pub struct Prepared {
    /// The model's corrections (`model.path`).
    pub model: Option<LiveModel>,
    /// The analog interpolator (`[analog]`).
    pub analog: Option<AnalogInterpolator>,
    /// The device, ready to open.
    pub device: DeviceRecipe,
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Prepared")
            .field("model", &self.model.is_some())
            .field("analog", &self.analog.is_some())
            .field("virtual", &self.device.is_virtual())
            .finish()
    }
}

/// A device whose settings and library are checked, not yet opened.
pub enum DeviceRecipe {
    /// hw-sim in the process: the device built from its settings, and its world.
    Simulated {
        /// The simulated MicroGiant and its world.
        sim: SimRecipe,
        /// On the virtual clock (`virtual`) or in real time (`sim`).
        virtual_clock: bool,
    },
    /// The vendor library, loaded, its symbols resolved; the device not opened.
    Vendor {
        /// The library's calls.
        bus: VendorBus,
        /// The configured name of its open call.
        open: String,
        /// The register map.
        map: RegisterMap,
    },
}

impl DeviceRecipe {
    /// Whether the device runs on the virtual clock.
    pub fn is_virtual(&self) -> bool {
        matches!(self, DeviceRecipe::Simulated { virtual_clock: true, .. })
    }

    /// Opens the device: the vendor's open call, or the simulator's clock starts now.
    pub fn open(self) -> Result<Box<dyn Device>, RunError> {
        Ok(match self {
            DeviceRecipe::Simulated { sim, virtual_clock } => sim.open(virtual_clock),
            DeviceRecipe::Vendor { mut bus, open, map, .. } => {
                bus.open(&open)?;
                Box::new(VendorDevice::new(bus, map, "vendor"))
            }
        })
    }
}

/// Every check of the start short of opening the device, on a configuration that
/// [`Config::validate`] accepted; returns what the start needs.
pub fn preflight(config: &Config) -> Result<Prepared, RunError> {
    check_cpu("realtime.cpu", config.realtime.cpu)?;
    check_cpu("realtime.relay_cpu", config.realtime.relay_cpu)?;
    check_ipc(config)?;
    check_record_dir(config)?;
    let model = load_model(config)?;
    if let Some(path) = &config.analog.calibration {
        check_file("analog.calibration", path)?;
    }
    let analog = crate::analog::load_analog(config)?;
    check_fit(config, model.as_ref())?;
    let device = prepare_device(config)?;
    Ok(Prepared { model, analog, device })
}

/// The model file `model.path` names, converted to corrections for the estimated
/// channel's resolution; `None` without one.
pub fn load_model(config: &Config) -> Result<Option<LiveModel>, RunError> {
    let Some(path) = &config.model.path else {
        return Ok(None);
    };
    check_file("model.path", path)?;
    let (counts_per_rev, key) = config.estimated_counts_per_rev();
    Ok(Some(LiveModel::load(path, counts_per_rev, config.servo.rate_hz, key)?))
}

pub(crate) fn invalid(key: &'static str, reason: String) -> RunError {
    RunError::Check { key, reason }
}

/// `path` exists, is a regular file and is not larger than [`MAX_INPUT_BYTES`].
pub fn check_file(key: &'static str, path: &Path) -> Result<(), RunError> {
    let meta = std::fs::metadata(path)
        .map_err(|e| invalid(key, format!("{}: cannot read: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(invalid(key, format!("{}: not a regular file", path.display())));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(invalid(
            key,
            format!(
                "{}: {} bytes, more than the {MAX_INPUT_BYTES} such a file may have",
                path.display(),
                meta.len()
            ),
        ));
    }
    Ok(())
}

/// The CPU `key` (`realtime.cpu`, `realtime.relay_cpu`) names is one this process may run on.
fn check_cpu(key: &'static str, cpu: i32) -> Result<(), RunError> {
    let Ok(cpu) = usize::try_from(cpu) else {
        return Ok(());
    };
    let allowed = allowed_cpus()
        .map_err(|e| invalid(key, format!("cannot read this process's CPU affinity: {e}")))?;
    if allowed.contains(&cpu) {
        return Ok(());
    }
    let list: Vec<String> = allowed.iter().map(usize::to_string).collect();
    Err(invalid(
        key,
        format!("CPU {cpu} is not one this process may run on (allowed: {})", list.join(", ")),
    ))
}

/// The CPUs this process may run on (its affinity mask).
fn allowed_cpus() -> Result<Vec<usize>, std::io::Error> {
    // SAFETY: a zeroed cpu_set_t is the empty set; sched_getaffinity fills at most its size,
    // and CPU_ISSET reads within it (the index is below CPU_SETSIZE).
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok((0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect())
    }
}

/// The service names and the root path make valid iceoryx2 names and paths.
fn check_ipc(config: &Config) -> Result<(), RunError> {
    crate::ipc_config(config).validate().map_err(|e| {
        let key = match e {
            IpcSetupError::InvalidRoot { .. } => "ipc.root",
            IpcSetupError::InvalidPrefix { .. } => "ipc.prefix",
            _ => "ipc",
        };
        invalid(key, shorten(&e.to_string()))
    })
}

/// The recording directory does not exist yet (the recording writer makes it, and refuses
/// an existing one) and can be made: its nearest existing ancestor is a directory.
fn check_record_dir(config: &Config) -> Result<(), RunError> {
    let Some(dir) = &config.record.dir else {
        return Ok(());
    };
    let at = dir.display();
    if dir.symlink_metadata().is_ok() {
        return Err(invalid(
            "record.dir",
            format!("{at}: already exists; refusing to overwrite it (name a new directory)"),
        ));
    }
    let mut ancestor = dir.parent();
    while let Some(a) = ancestor {
        if a.as_os_str().is_empty() || a.exists() {
            break;
        }
        ancestor = a.parent();
    }
    match ancestor {
        Some(a) if !a.as_os_str().is_empty() && !a.is_dir() => {
            Err(invalid("record.dir", format!("{at}: {} is not a directory", a.display())))
        }
        _ => Ok(()),
    }
}

/// The estimator accepts the fit, with the model's clock correction applied.
fn check_fit(config: &Config, model: Option<&LiveModel>) -> Result<(), RunError> {
    let mut fit = LoopSettings::from_config(config).fit;
    if let Some(model) = model {
        fit.clock_hz = model.corrections().clock_hz(fit.clock_hz);
    }
    TimeStampEstimator::<{ estimator::REGISTER_DEPTH }>::new(fit)
        .map(drop)
        .map_err(|e| RunError::Loop(LoopError::Estimator(e)))
}

fn prepare_device(config: &Config) -> Result<DeviceRecipe, RunError> {
    let d = &config.device;
    if d.backend == Backend::Vendor {
        let Some(path) = d.vendor.library.as_deref() else {
            return Err(invalid(
                "device.vendor.library",
                "required with device.backend = \"vendor\"".into(),
            ));
        };
        let bus = VendorBus::resolve(path, &d.vendor.symbols)?;
        return Ok(DeviceRecipe::Vendor {
            bus,
            open: d.vendor.symbols.open.clone(),
            map: d.vendor.registers,
        });
    }
    Ok(DeviceRecipe::Simulated {
        sim: SimRecipe::prepare(config)?,
        virtual_clock: d.backend == Backend::Virtual,
    })
}
