//! # daemon: `stampd`, the servo-loop daemon
//!
//! Polls a MicroGiant (real, through the vendor library, or simulated by hw-sim) at the
//! servo rate, freezes its clock, reads the last five time stamps per channel, fits them
//! with the [`estimator`] and publishes position, velocity and acceleration every cycle
//! over iceoryx2; takes the controller's command and applies it to the DAC, safely.
//!
//! - [`Config`]: the one TOML file (`deploy/stampd.toml` documents every key), validated
//!   with errors naming key and reason; `stampd --check-config FILE`.
//! - [`Device`]: freeze and read a [`Snapshot`], write the DAC, configure the trigger mode.
//!   Backends: `sim` ([`SimDevice`], hw-sim in the process on the monotonic clock),
//!   `virtual` ([`VirtualDevice`], on a virtual clock, back to back, deterministic; with
//!   `loop.sync` it waits for each cycle's command) and `vendor` ([`VendorDevice`], the
//!   vendor library loaded with `libloading`, configurable symbols and register map).
//! - [`ServoLoop`]: one cycle = wake at an absolute deadline ([`Timer`]), apply the newest
//!   command (watchdog, output limit), freeze and read, decode and fit, publish estimate and
//!   raw snapshot ([`Publisher`]; iceoryx2's `DaemonPorts`, or [`MemoryPublisher`] in
//!   tests), account latency, compute time and overruns, statistics every N cycles.
//! - [`run`]: the daemon as `stampd` runs it: device, [`Housekeeping`] thread (logging,
//!   systemd pings, recordings, dead-node sweeps, fed through a bounded queue), the loop on
//!   its own thread with [`realtime`] set-up, and 0 V on the DAC at the end (`stampd`'s
//!   SIGTERM and SIGINT handlers set the flag [`run`] stops on).
//! - [`LiveModel`]: the stamp-lab model file `model.path` names (`stamp-lab-model/1`,
//!   `lab/MODEL.md`), read and converted to [`estimator::Corrections`] at start, applied
//!   every cycle by [`TimeStampEstimator::estimate_corrected`](estimator::TimeStampEstimator::estimate_corrected)
//!   with the operating condition [`OperatingTracker`](::model::OperatingTracker) builds from the previous cycle's
//!   command and estimates (see [Models](#models)).
//! - [`sd_notify`]: `READY=1` after the first published cycle, `WATCHDOG=1` while the loop
//!   advances, `STOPPING=1` at shutdown, written by hand to `$NOTIFY_SOCKET`.
//!
//! ## What the loop does not do
//! After start, [`ServoLoop::run_cycle`] allocates nothing, takes no lock, logs nothing and
//! makes no system call beyond the device, the clock and iceoryx2 (test `allocation`:
//! 20 000 cycles, 0 allocations). iceoryx2 0.10 itself allocates 48 bytes per loaned
//! sample (2 per cycle, 3 on statistics cycles), freed before the call returns: there is
//! no non-allocating send path (measured and documented in `ipc`).
//!
//! ## Models
//! The flow is recordings → stamp-lab → model → back into the estimator: `stampctl log`
//! (or `hw-sim record`) writes a recording, `stamp-lab diagnose`/`add` finds and fits the
//! missing effects and writes the model file, and the daemon loads that file
//! (`model.path`, `--model`) and applies its corrections live, as `stamp-lab replay` does
//! offline. Both read it with the `model` crate's one loader, the one home of the model
//! format and of the terms the estimator applies. Errors in the model file stop the daemon at start,
//! and `stampd --check-config`, naming the file, the line and the key. The per-transition
//! table and the cycle's operating history are allocated at start; nothing per cycle.
//!
//! What the corrections assume: the table is indexed by the count modulo a revolution, so
//! the model only holds while count 0 is where it was in the recording it was fitted on
//! (the same daemon run, or a device whose counter starts at the same angle; there is no
//! index pulse yet). The side of the play uses 5 % of the largest drive seen *so far* as its
//! threshold (replay knows the whole recording's). What the estimator has no input for, the
//! drift's trend and the acceleration-driven twist's rate, the loop adds to each estimate
//! with the function replay uses ([`CorrectionTerms::after_estimate`](::model::CorrectionTerms::after_estimate)); the drift's
//! time origin is the daemon's first freeze (replay's is the recording's first, the same
//! for a recording made by `[record]` from the start).
//!
//! ## Safety
//! The DAC is at 0 V at start, without a controller, until the controller's first command,
//! when the command watchdog trips, on a device error (then the loop reconnects with
//! back-off and resumes), and on SIGTERM or SIGINT before exit. Commands are clamped to
//! `output.limit_volts`. Every case is flagged in the samples (`FLAG_*`).
//!
//! The watchdog arms at the controller's first command (not when it attaches) and disarms
//! when it detaches or sends `COMMAND_ZERO`. A cycle without the answer to the newest
//! estimate holds the previous command and is counted *late* (`Stats::commands_late`); only
//! a silence as long as its timeout trips it. The timeout is a time, the longer of
//! `output.watchdog_cycles` periods and `output.watchdog_ms` (20 ms by default: 200 cycles
//! at 10 kHz, five times the longest gap between a controller's answers measured over 60 s
//! at 10 kHz on the loaded development machine, so an ordinary scheduling delay of the
//! controller is not a trip), taken on the cycle grid: cycles skipped by an overrun count.
//!
//! A published estimate is never silently wrong: a freeze time that does not advance (a
//! stuck system-time register) gives the plain count, flagged `FLAG_TIME_STUCK`; a
//! non-finite estimate gives the count, flagged `FLAG_NOT_FINITE`; a counter that jumps or
//! disagrees with its stamps is flagged `FLAG_GLITCH`. Each is logged once per episode, at
//! its start and its end with its length, by the housekeeping thread (never by the loop).
//!
//! ## Command timing
//! By default the command answering cycle k is written at the start of cycle k + 1 (one
//! period of dead time). With `loop.same_cycle` the loop publishes cycle k's estimate, then
//! waits for the answer to it until the command deadline (`loop.command_deadline`, a
//! fraction of the period, at most half) and writes it in cycle k; an answer after the
//! deadline is written in cycle k + 1 and counted late. The wait never passes the deadline,
//! so a controller that never answers cannot make the loop overrun; in real time it sleeps
//! in 10 µs steps, leaving the CPU to a controller that shares it. Each estimate carries
//! `command_deadline_ns`, and `command_ns` tells when the DAC got the command it reports.
//! `loop.horizon_to_dac` predicts the estimate to the DAC write (one period, or the command
//! deadline). The mode is off by default until it measures well on a quiet machine (on the
//! loaded development machine most answers missed a 200 µs deadline).
//!
//! ## Analog encoders
//! With `[analog]` enabled the device also reads ADC inputs 1 and 2 at each freeze and the
//! loop runs the estimator's [`AnalogInterpolator`](estimator::AnalogInterpolator) on the
//! estimated channel's count, corrected by stamp-lab's calibration table
//! ([`load_analog`]); every sample carries `analog_position`, `analog_rough`,
//! `analog_flags` and `analog_enabled` beside the time-stamp estimate.
//!
//! ## Permissions
//! iceoryx2's resources are owner-only: the daemon and its clients run as one service user
//! (`deploy/stampd.service` runs as `stampd`; members of the `stampd` group run clients as
//! it, README "Deployment and permissions"). A client without access is told so
//! ([`ipc::IpcSetupError::PermissionDenied`]).
//!
//! ## The start's checks
//! [`preflight`] is every check of the start short of opening the device; `stampd
//! --check-config` runs it and [`run`] runs it first, so the two refuse the same
//! configurations with the same message (test `config_errors`). [`run`] then creates the
//! iceoryx2 services before it opens the device: a second daemon on the same services is
//! refused without touching the device the first one drives. Real time needs `LimitRTPRIO` and
//! `LimitMEMLOCK` (or root); without them the daemon says so once, runs best effort and
//! flags every sample [`FLAG_RT_NOT_OBTAINED`], unless `--require-rt` makes that an error.
//!
//! ## Example
//! Ten cycles on the virtual device (the simulated MicroGiant on a virtual clock, its default
//! plant), with the in-memory publisher:
//! ```
//! use daemon::{Config, LoopSettings, MemoryPublisher, ServoLoop, VirtualTimer};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let config = Config::parse("[device]\nbackend = \"virtual\"\n", "<example>")?;
//! let device = daemon::open_device(&config)?;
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
//! // The default plant turns channel 1 at 700 counts/s: at 9 ms the shaft is at 6.3 counts.
//! assert!((last.position - 6.3).abs() < 0.01, "{}", last.position);
//! # Ok(())
//! # }
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

// One fact, three crates that may not depend on each other: the stamp depth of the device
// (microgiant), of the register decoder (estimator) and of the shared-memory raw snapshot
// (shm-schema). The daemon joins them, so it checks them at compile time.
const _: () = assert!(
    microgiant::STAMP_SLOTS == estimator::REGISTER_DEPTH
        && microgiant::STAMP_SLOTS == shm_schema::STAMP_REGISTERS,
    "the stamp depth differs between microgiant, estimator and shm-schema"
);

// The estimator's defaults (it depends on no crate of ours) are the MicroGiant's clock and
// ADC.
const _: () = assert!(
    estimator::DEFAULT_CLOCK_HZ == microgiant::CLOCK_HZ
        && estimator::DEFAULT_ADC_MAX == microgiant::ADC_MAX,
    "the estimator's default clock or ADC differs from the MicroGiant's"
);

// The storage mode's two encodings: the device's mode register (microgiant) and the raw
// snapshot's byte (shm-schema, which depends on no crate of ours) use the same numbers.
const _: () = assert!(
    shm_schema::TRIGGER_NORMAL as u16 == microgiant::MODE_NORMAL
        && shm_schema::TRIGGER_SKIP as u16 == microgiant::MODE_SKIP
        && shm_schema::TRIGGER_DELAY as u16 == microgiant::MODE_DELAY,
    "the storage mode's wire encoding differs from the device's"
);

// shm-schema copies the estimator's flag bits (it depends on no crate of ours): the daemon
// publishes the estimator's bits under shm-schema's names, so they must be equal.
const _: () = {
    use estimator::Flags;
    assert!(
        Flags::NO_STAMPS.bits() == shm_schema::FLAG_NO_STAMPS
            && Flags::CLAMPED.bits() == shm_schema::FLAG_CLAMPED
            && Flags::VELOCITY_BOUNDED.bits() == shm_schema::FLAG_VELOCITY_BOUNDED
            && Flags::REDUCED_ORDER.bits() == shm_schema::FLAG_REDUCED_ORDER
            && Flags::LOST_TRANSITIONS.bits() == shm_schema::FLAG_LOST_TRANSITIONS
            && Flags::DIRECTION_GUESSED.bits() == shm_schema::FLAG_DIRECTION_GUESSED
            && Flags::NO_VELOCITY.bits() == shm_schema::FLAG_NO_VELOCITY
            && Flags::CORRECTION_CLAMPED.bits() == shm_schema::FLAG_CORRECTION_CLAMPED,
        "an estimator flag bit differs from shm-schema's copy"
    );
};

mod analog;
pub mod config;
mod device;
mod episode;
mod events;
mod excerpt;
mod histogram;
mod housekeeping;
mod ipc_publisher;
mod model;
mod preflight;
mod publisher;
pub mod realtime;
mod record;
mod runner;
pub mod sd_notify;
mod servo_loop;
mod timer;

pub use analog::{load_analog, load_table, AnalogSetupError};
pub use config::{AnalogSection, Backend, Config, ConfigError};
pub use device::{
    BoxedPlant, ChannelRegisters, ChannelSetup, ChannelSnapshot, Device, DeviceError, Link,
    RegisterBus, RegisterDevice, RegisterMap, SimBus, SimDevice, SimRecipe, SimSetupError,
    Snapshot, VendorBus, VendorDevice, VendorLoadError, VendorSymbols, VirtualDevice, VirtualTime,
    MAX_TAP_CAPACITY,
};
pub use events::{CycleRecord, Event, StatsSummary};
pub use histogram::LatencyHistogram;
pub use housekeeping::{Housekeeping, HousekeepingSetup, HousekeepingSummary};
pub use ipc_publisher::{ipc_config, open_ports};
pub use model::LiveModel;
pub use preflight::{check_file, load_model, preflight, DeviceRecipe, Prepared, MAX_INPUT_BYTES};
pub use publisher::{MemoryPublisher, PublishError, Publisher, Responder};
pub use record::{RecordStatus, Recorder};
pub use runner::{check_config, open_device, run, RunError, RunSummary, EVENT_QUEUE};
pub use servo_loop::{Counters, CycleOutcome, LoopError, LoopSettings, ServoLoop};
pub use shm_schema::{
    Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality, Stats,
    COMMAND_ENABLE, COMMAND_ZERO, FLAG_DEADLINE_MISSED, FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED,
    FLAG_GLITCH, FLAG_LOST_STAMPS, FLAG_NOT_FINITE, FLAG_NO_CONTROLLER, FLAG_OUTPUT_CLAMPED,
    FLAG_PREDICTED, FLAG_RT_NOT_OBTAINED, FLAG_STOPPING, FLAG_TIME_STUCK, FLAG_WATCHDOG_TRIPPED,
    NO_AGE, NO_CYCLE,
};
pub use timer::{monotonic_ns, MonotonicTimer, Timer, VirtualTimer};
