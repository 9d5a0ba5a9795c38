//! Putting the daemon together: open the device the configuration names, start the
//! housekeeping thread, run the loop on its own (real-time) thread until stopped, and set
//! the DAC to 0 V before returning.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::config::{Backend, Config};
use crate::device::{Device, DeviceError, VendorLoadError};
use crate::housekeeping::{Housekeeping, HousekeepingSetup, HousekeepingSummary};
use crate::preflight::{preflight, Prepared};
use crate::publisher::Publisher;
use crate::realtime::{self, RealtimeReport};
use crate::record::Recorder;
use crate::sd_notify::{self, Notifier};
use crate::servo_loop::{Counters, LoopError, LoopSettings, ServoLoop};
use crate::timer::{MonotonicTimer, Timer, VirtualTimer};
use shm_schema::Stats;

/// Capacity of the loop's event queue.
pub const EVENT_QUEUE: usize = 8192;
/// Stack of the loop thread beyond the prefaulted part, bytes.
const LOOP_STACK_BYTES: usize = 2 << 20;

/// Why the daemon could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The simulated device or its world could not be built.
    #[error(transparent)]
    Sim(#[from] crate::device::SimSetupError),
    /// The vendor library could not be loaded.
    #[error(transparent)]
    Vendor(#[from] VendorLoadError),
    /// The configuration file is invalid.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// The model file is unusable (the error names the file, the line and the key).
    #[error("model.path")]
    Model(#[from] ::model::ModelError),
    /// The analog interpolator's calibration table is unusable.
    #[error(transparent)]
    Analog(#[from] crate::analog::AnalogSetupError),
    /// A value the start checks against the machine or the file system (CPU, paths,
    /// files, sizes) is unusable.
    #[error("{key}: {reason}")]
    Check {
        /// The configuration key, dotted.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The loop could not start.
    #[error(transparent)]
    Loop(#[from] LoopError),
    /// Real time was required and not obtained.
    #[error(transparent)]
    Realtime(#[from] realtime::RealtimeRequired),
    /// The publisher could not be created.
    #[error("ipc")]
    Publisher(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A thread could not be started, or `NOTIFY_SOCKET` opened.
    #[error("{what}")]
    Io {
        /// What failed (`NOTIFY_SOCKET`, `loop thread`, ...).
        what: &'static str,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The recording could not be started.
    #[error("record.dir")]
    Record(#[source] recording::RecordingError),
    /// A state the start never reaches (a bug), named.
    #[error("{0}")]
    Internal(&'static str),
}

impl RunError {
    fn io(what: &'static str) -> impl FnOnce(std::io::Error) -> RunError {
        move |source| RunError::Io { what, source }
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// The loop's counters.
    pub counters: Counters,
    /// The final statistics.
    pub stats: Stats,
    /// The DAC read back after the final 0 V write (an error when the device is gone).
    pub final_dac: Result<f64, DeviceError>,
    /// What real-time set-up obtained.
    pub realtime: RealtimeReport,
    /// What the housekeeping thread saw.
    pub housekeeping: HousekeepingSummary,
    /// Wake-up latency, ns: minimum, median, 99th and 99.9th percentile, maximum.
    pub latency_ns: [u64; 5],
    /// Compute time per cycle, ns: median and maximum.
    pub compute_ns: [u64; 2],
}

/// Opens the device the configuration names, after the checks of [`preflight`].
pub fn open_device(config: &Config) -> Result<Box<dyn Device>, RunError> {
    preflight(config)?.device.open()
}

impl Timer for Box<dyn Timer + Send> {
    fn now_ns(&self) -> u64 {
        (**self).now_ns()
    }
    fn wait_until(&mut self, deadline_ns: u64) -> u64 {
        (**self).wait_until(deadline_ns)
    }
    fn pause(&mut self, until_ns: u64) {
        (**self).pause(until_ns)
    }
}

/// Runs the daemon until `stop` is set (or `loop.max_cycles`): opens the device, starts
/// housekeeping, runs the loop on a thread of its own with the real-time set-up, and sets
/// the DAC to 0 V at the end. The publisher is made on the loop thread by `make_publisher`.
pub fn run<P, F, E>(
    config: &Config,
    make_publisher: F,
    stop: &AtomicBool,
) -> Result<RunSummary, RunError>
where
    P: Publisher,
    F: FnOnce() -> Result<P, E> + Send,
    E: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    // Every check first (the same function as `--check-config`): a bad file must not
    // leave a device opened.
    let Prepared { model, analog, device } = preflight(config)?;
    let is_virtual = device.is_virtual();
    let settings = LoopSettings::from_config(config);
    let notifier = Notifier::from_env().map_err(RunError::io("NOTIFY_SOCKET"))?;
    let recorder = match &config.record.dir {
        Some(dir) => Some(
            Recorder::create(dir, config, config.device.backend != Backend::Vendor)
                .map_err(RunError::Record)?,
        ),
        None => None,
    };
    let record_status = recorder.as_ref().map(Recorder::status);
    let setup = HousekeepingSetup {
        notifier,
        watchdog: sd_notify::watchdog_interval(),
        recorder,
        poll: std::time::Duration::from_millis(5),
        ipc: Some(crate::ipc_config(config)),
    };
    let (tx, rx) = crossbeam_channel::bounded(EVENT_QUEUE);
    let rt = config.realtime;
    let spin_ns = u64::from(config.servo.spin_us) * 1000;
    // The prefaulted stack must fit in the thread's stack, with room for the loop itself.
    let stack_bytes = rt.prefault_stack_kib as usize * 1024 + LOOP_STACK_BYTES;
    std::thread::scope(|scope| {
        let handle = std::thread::Builder::new()
            .name("stampd-loop".into())
            .stack_size(stack_bytes)
            .spawn_scoped(scope, move || {
                let mut pending = PendingSetup(Some(setup));
                // Back to back on the virtual clock, SCHED_FIFO would take a CPU from
                // everything else for the whole run: the virtual backend runs without it.
                let report = if is_virtual {
                    realtime::not_requested("the virtual backend runs without real time")
                } else {
                    realtime::setup_current_thread(&rt)
                };
                realtime::check(&report, rt.require)?;
                if !report.obtained() {
                    tracing::warn!(
                        "running best effort, without real-time guarantees: {}",
                        report.problems.join("; ")
                    );
                }
                let timer: Box<dyn Timer + Send> = if is_virtual {
                    Box::new(VirtualTimer::new())
                } else {
                    Box::new(MonotonicTimer::new(spin_ns))
                };
                // The services before the device: a second daemon on the same services is
                // refused here, before it opens (and resets) the device the first one drives.
                let publisher = make_publisher().map_err(|e| RunError::Publisher(e.into()))?;
                let device = device.open()?;
                let mut servo = ServoLoop::new(settings, device, publisher, timer)?
                    .with_events(tx)
                    .with_realtime(report.fifo && (report.memory_locked || !rt.lock_memory));
                if let Some(status) = record_status {
                    servo = servo.with_record_status(status);
                }
                if let Some(model) = model {
                    tracing::info!("model {}: {}", model.path().display(), model.describe());
                    for effect in model.not_applied() {
                        tracing::warn!(
                            "model {}: [{}] is not applied by the daemon (stamp-lab replay \
                             applies it); the estimates are not corrected for it",
                            model.path().display(),
                            effect.name()
                        );
                    }
                    servo = servo.with_model(model)?;
                }
                if let Some(analog) = analog {
                    tracing::info!(
                        "analog interpolator: calibration table of {} points",
                        analog.table().len()
                    );
                    servo = servo.with_analog(analog);
                }
                let setup = pending
                    .0
                    .take()
                    .ok_or(RunError::Internal("housekeeping set-up already taken"))?;
                let housekeeping = Housekeeping::spawn(setup, rx, servo.progress())
                    .map_err(RunError::io("housekeeping thread"))?;
                servo.run(stop);
                let final_dac = servo.safe_stop();
                let stats = servo.stats();
                let counters = *servo.counters();
                let latency_ns = servo.latency().summary();
                let compute_ns = [servo.compute().quantile_ns(0.5), servo.compute().max_ns()];
                drop(servo);
                let housekeeping = housekeeping.finish();
                Ok(RunSummary {
                    counters,
                    stats,
                    final_dac,
                    realtime: report,
                    housekeeping,
                    latency_ns,
                    compute_ns,
                })
            })
            .map_err(RunError::io("loop thread"))?;
        handle.join().unwrap_or_else(|_| Err(RunError::Internal("the loop thread panicked")))
    })
}

/// The housekeeping set-up until the loop starts: a start that fails before removes the
/// recording it created (a retry would otherwise be refused by the directory it left).
struct PendingSetup(Option<HousekeepingSetup>);

impl Drop for PendingSetup {
    fn drop(&mut self) {
        if let Some(rec) = self.0.take().and_then(|s| s.recorder) {
            if let Err(e) = rec.discard() {
                tracing::warn!("removing the recording of a failed start: {e}");
            }
        }
    }
}

/// Checks a configuration file without starting: [`Config::load`], then [`preflight`], the
/// checks the start runs; opens no device.
pub fn check_config(path: &Path) -> Result<Config, RunError> {
    let config = Config::load(path)?;
    preflight(&config)?;
    Ok(config)
}
