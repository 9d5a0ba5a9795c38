//! The daemon's configuration: one TOML file (`deploy/stampd.toml` documents every key),
//! validated at start with errors that name the key and the reason.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::device::{RegisterMap, VendorSymbols};

/// Lowest servo rate, Hz.
pub const MIN_RATE_HZ: f64 = 100.0;
/// Highest servo rate, Hz.
pub const MAX_RATE_HZ: f64 = 20_000.0;

/// Largest configuration file, bytes (the shipped one is 8 KiB).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;
/// Largest `realtime.prefault_stack_kib`, KiB: the loop thread's stack is this much larger
/// than the prefaulted part, and all of it is locked in memory.
pub const MAX_PREFAULT_STACK_KIB: u32 = 64 * 1024;
/// Highest CPU number the affinity call can name (`CPU_SETSIZE - 1`).
pub const MAX_CPU: i32 = 1023;
/// Longest `ipc.prefix`, bytes: iceoryx2 service names are at most 255 bytes, and the
/// longest of ours is `<prefix>/estimate-event`.
pub const MAX_PREFIX_BYTES: usize = 255 - "/estimate-event".len();
/// Plausible device stamp clocks, Hz (the MicroGiant's is 20 MHz).
pub const CLOCK_HZ_RANGE: std::ops::RangeInclusive<f64> = 1e3..=1e10;

/// `x` for a message: plain when short, in exponent form when plain would be long (1e300
/// has 301 digits).
fn number(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-6..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Reads at most [`MAX_CONFIG_BYTES`] of the file at `path`; a larger one is an error
/// (nothing unbounded is read into memory).
fn read_bounded(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1).read_to_string(&mut text)?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {MAX_CONFIG_BYTES} bytes: not a stampd configuration"),
        ));
    }
    Ok(text)
}

/// A configuration that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path:?}: cannot read: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message, not a `source`: it would be printed twice).
        error: std::io::Error,
    },
    /// The file is not valid TOML for a configuration (unknown key, wrong type, ...).
    #[error("{origin}: {message}")]
    Parse {
        /// The file, or `<string>`.
        origin: String,
        /// The parser's message (names the key and the line).
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{origin}: {key}: {reason}")]
    Invalid {
        /// The file, or `<string>`.
        origin: String,
        /// The key, dotted (`loop.rate_hz`).
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// Which device the daemon drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// hw-sim in-process, in real time.
    #[default]
    Sim,
    /// hw-sim in-process on a virtual clock, back to back, deterministic.
    Virtual,
    /// The vendor library, loaded at start.
    Vendor,
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sim" => Ok(Backend::Sim),
            "virtual" => Ok(Backend::Virtual),
            "vendor" => Ok(Backend::Vendor),
            other => Err(format!(
                "unknown backend {other:?} (expected sim, virtual or vendor)"
            )),
        }
    }
}

/// How a channel stores transitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum StorageMode {
    /// Every transition.
    #[default]
    Normal,
    /// Every `(skip + 1)`-th.
    Skip,
    /// The first after `skip_delay` delay units.
    Delay,
}

/// `[loop]`: timing of the servo loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopSection {
    /// Servo rate, Hz, 100 to 20 000.
    pub rate_hz: f64,
    /// Busy-wait this long before each deadline instead of sleeping through it, µs.
    pub spin_us: u32,
    /// Prediction horizon: estimate for the freeze time plus this, µs.
    pub horizon_us: f64,
    /// Publish statistics every this many cycles.
    pub stats_every: u32,
    /// Stop after this many cycles (0: run until SIGTERM).
    pub max_cycles: u64,
    /// Synchronous mode (virtual backend): wait for the controller's answer each cycle.
    pub sync: bool,
    /// Synchronous mode: longest wait for a command, ms.
    pub sync_timeout_ms: u32,
    /// Same-cycle command: after publishing a cycle's estimate the loop waits for the
    /// answer to it until the command deadline and writes it in the same cycle.
    pub same_cycle: bool,
    /// Same-cycle command: the command deadline, as a fraction of the period after the
    /// cycle's deadline (0.01 to 0.5).
    pub command_deadline: f64,
    /// Predict the estimate to the time the DAC is written (the horizon adds one period in
    /// the next-cycle mode, the command deadline in the same-cycle mode).
    pub horizon_to_dac: bool,
}

impl Default for LoopSection {
    fn default() -> Self {
        LoopSection {
            rate_hz: 1000.0,
            spin_us: 0,
            horizon_us: 0.0,
            stats_every: 1000,
            max_cycles: 0,
            sync: false,
            sync_timeout_ms: 100,
            same_cycle: false,
            command_deadline: 0.2,
            horizon_to_dac: false,
        }
    }
}

/// `[estimator]`: the time-stamp fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorSection {
    /// Choose order and window each cycle, up to `order` and `stamps` (the default).
    pub adaptive: bool,
    /// Polynomial order (adaptive: the highest).
    pub order: u8,
    /// Stamps in the fit window (≥ order + 1, ≤ 16; adaptive: the largest).
    pub stamps: u8,
    /// Device stamp clock, Hz.
    pub clock_hz: f64,
}

impl Default for EstimatorSection {
    fn default() -> Self {
        let fit = estimator::FitConfig::default();
        EstimatorSection {
            adaptive: fit.adaptive,
            order: fit.order,
            stamps: fit.stamps,
            clock_hz: fit.clock_hz,
        }
    }
}

/// `[channels]`: which encoder is estimated, which is the reference, how they store.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelsSection {
    /// The estimated channel, 1 or 2.
    pub estimate: u8,
    /// The reference channel, 1 or 2, or 0 for none.
    pub reference: u8,
    /// Storage mode of the estimated channel.
    pub mode: StorageMode,
    /// Skip count or delay units.
    pub skip_delay: u16,
    /// Delay-mode resolution, seconds per delay unit.
    pub delay_resolution_s: f64,
    /// A count change larger than this in one cycle is a glitch.
    pub glitch_counts: u32,
    /// Counts per revolution of channel 1 (4 × lines), for recordings.
    pub ch1_counts_per_rev: u32,
    /// Counts per revolution of channel 2, for recordings.
    pub ch2_counts_per_rev: u32,
}

impl Default for ChannelsSection {
    fn default() -> Self {
        ChannelsSection {
            estimate: 1,
            reference: 2,
            mode: StorageMode::Normal,
            skip_delay: 0,
            delay_resolution_s: 25e-6,
            glitch_counts: 10_000,
            ch1_counts_per_rev: 400,
            ch2_counts_per_rev: 20_000,
        }
    }
}

/// `[device.vendor]`: the vendor library.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct VendorSection {
    /// Path of the vendor library (required with `backend = "vendor"`).
    pub library: Option<PathBuf>,
    /// Symbol names and status codes.
    pub symbols: VendorSymbols,
    /// Register map (default: the MicroGiant's).
    pub registers: RegisterMap,
}

/// `[device]`: the backend.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeviceSection {
    /// `sim`, `virtual` or `vendor`.
    pub backend: Backend,
    /// Simulated backends: an hw-sim scenario TOML for the world (default: constant
    /// velocities, 700 and 35 000 counts/s).
    pub scenario: Option<PathBuf>,
    /// Simulated backends: an hw-sim `DeviceConfig` TOML (clock, drift, faults).
    pub sim_device: Option<PathBuf>,
    /// Device errors: first reconnect attempt after this many cycles; doubles each failure.
    pub reconnect_initial_cycles: u32,
    /// Device errors: the longest back-off between attempts, cycles.
    pub reconnect_max_cycles: u32,
    /// The vendor library.
    pub vendor: VendorSection,
}

/// `[output]`: the DAC.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSection {
    /// Commands are clamped to ±this, volts (0 < limit ≤ 10).
    pub limit_volts: f64,
    /// With a controller commanding, no fresh command for this many cycles → 0 V.
    pub watchdog_cycles: u32,
    /// ... and for at least this long, ms (so a fast loop does not trip on an ordinary
    /// scheduling delay of the controller).
    pub watchdog_ms: f64,
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            limit_volts: 10.0,
            watchdog_cycles: 3,
            watchdog_ms: 2.0,
        }
    }
}

/// `[realtime]`: scheduling and memory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RealtimeSection {
    /// Try to get SCHED_FIFO, memory locking and affinity.
    pub enabled: bool,
    /// SCHED_FIFO priority, 1 to 99.
    pub priority: u8,
    /// Pin the loop thread to this CPU (`-1`: no pinning).
    pub cpu: i32,
    /// Lock all memory (`mlockall`).
    pub lock_memory: bool,
    /// Touch this much stack before the loop starts, KiB.
    pub prefault_stack_kib: u32,
    /// Exit with an error when real-time scheduling is not obtained.
    pub require: bool,
}

impl Default for RealtimeSection {
    fn default() -> Self {
        RealtimeSection {
            enabled: true,
            priority: 80,
            cpu: -1,
            lock_memory: true,
            prefault_stack_kib: 256,
            require: false,
        }
    }
}

/// `[ipc]`: shared-memory services.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IpcSection {
    /// Service name prefix: services are `<prefix>/estimate`, `/raw`, `/stats`, `/command`.
    pub prefix: String,
    /// iceoryx2 root path (empty: iceoryx2's default).
    pub root: String,
}

impl Default for IpcSection {
    fn default() -> Self {
        IpcSection {
            prefix: shm_schema::DEFAULT_PREFIX.into(),
            root: String::new(),
        }
    }
}

/// `[model]`: a stamp-lab model file (`stamp-lab-model/1`, `lab/MODEL.md`) whose
/// corrections the loop applies live.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSection {
    /// Path of the model file (none: the ideal model, stamps used as read). Read and
    /// converted at start (and by `--check-config`).
    pub path: Option<PathBuf>,
}

/// `[analog]`: an analog sin/cos encoder on the estimated channel, read by ADC inputs 1
/// (`a`) and 2 (`b`) and interpolated between its lines each cycle (the second seed thesis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalogSection {
    /// Run the interpolator (and read the ADCs each cycle).
    pub enabled: bool,
    /// ADC code of each signal's zero, `[a, b]`.
    pub center: [f64; 2],
    /// Amplitude of each signal, ADC codes.
    pub amplitude: [f64; 2],
    /// The counter's value mod 4 while `(a, b)` is in the first quadrant, 0 to 3.
    pub first_quadrant_count: u8,
    /// Smallest normalised radius taken as a signal (below: flagged, no angle).
    pub min_radius: f64,
    /// A channel whose code stands still this many cycles is dead (0: only when it stands
    /// still while the counter moves two counts).
    pub stuck_samples: u32,
    /// Largest deviation of the normalised radius from 1, fraction (above: flagged).
    pub max_radius_error: f64,
    /// Largest distance, lines, between the analog position and the counter's quarter line
    /// (above 0.125, below 0.5).
    pub max_disagreement: f64,
    /// Calibration table from `stamp-lab calibrate-analog` (`[analog_calibration]`,
    /// `lab/ANALOG.md`); none: the rough position, flagged uncalibrated.
    pub calibration: Option<PathBuf>,
}

impl Default for AnalogSection {
    fn default() -> Self {
        let d = estimator::AnalogConfig::default();
        AnalogSection {
            enabled: false,
            center: d.center,
            amplitude: d.amplitude,
            first_quadrant_count: d.first_quadrant_count,
            min_radius: d.min_radius,
            stuck_samples: d.stuck_samples,
            max_radius_error: d.max_radius_error,
            max_disagreement: d.max_disagreement,
            calibration: None,
        }
    }
}

impl AnalogSection {
    /// The interpolator's configuration.
    pub fn interpolator_config(&self) -> estimator::AnalogConfig {
        estimator::AnalogConfig {
            center: self.center,
            amplitude: self.amplitude,
            first_quadrant_count: self.first_quadrant_count,
            adc_max: microgiant::ADC_MAX,
            min_radius: self.min_radius,
            stuck_samples: self.stuck_samples,
            max_radius_error: self.max_radius_error,
            max_disagreement: self.max_disagreement,
        }
    }
}

/// `[record]`: what the housekeeping thread writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct RecordSection {
    /// Write a `stampd-recording/1` of every cycle to this directory (none: no recording).
    pub dir: Option<PathBuf>,
}

/// `[units]`: the user's units, carried to clients (`<prefix>/units`); estimates, commands
/// and recordings stay in counts. `value = offset + counts * per_count`, as LinuxCNC's
/// `scale` (inverted: this is units per count).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnitsSection {
    /// The unit's name, 1 to 24 bytes (`"mm"`, `"deg"`).
    pub name: String,
    /// Units per count of the estimated channel (finite, not zero; negative reverses).
    pub per_count: f64,
    /// The value, in units, at count 0.
    pub offset: f64,
}

impl Default for UnitsSection {
    fn default() -> Self {
        UnitsSection {
            name: "counts".into(),
            per_count: 1.0,
            offset: 0.0,
        }
    }
}

impl UnitsSection {
    /// The units as the daemon publishes them; the error names the key.
    pub fn to_units(&self) -> Result<shm_schema::Units, (&'static str, String)> {
        if !(self.per_count.is_finite() && self.per_count != 0.0) {
            return Err((
                "units.per_count",
                format!("{} is not a finite, non-zero number", self.per_count),
            ));
        }
        if !self.offset.is_finite() {
            return Err(("units.offset", format!("{} is not finite", self.offset)));
        }
        shm_schema::Units::new(&self.name, self.per_count, self.offset)
            .map_err(|e| ("units.name", format!("`{}`: {e}", self.name)))
    }
}

/// The whole configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// `[loop]`.
    #[serde(rename = "loop")]
    pub servo: LoopSection,
    /// `[estimator]`.
    pub estimator: EstimatorSection,
    /// `[channels]`.
    pub channels: ChannelsSection,
    /// `[device]`.
    pub device: DeviceSection,
    /// `[output]`.
    pub output: OutputSection,
    /// `[realtime]`.
    pub realtime: RealtimeSection,
    /// `[ipc]`.
    pub ipc: IpcSection,
    /// `[model]`.
    pub model: ModelSection,
    /// `[record]`.
    pub record: RecordSection,
    /// `[analog]`.
    pub analog: AnalogSection,
    /// `[units]`.
    pub units: UnitsSection,
}

impl Config {
    /// Reads and validates the file at `path`.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = read_bounded(path).map_err(|error| ConfigError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        Config::parse(&text, &path.display().to_string())
    }

    /// Parses and validates TOML `text`; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let config: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_string(),
            // The parser quotes the offending line: a short excerpt of it.
            message: crate::excerpt::shorten(e.to_string().trim_end()),
        })?;
        config.validate(origin)?;
        Ok(config)
    }

    /// Checks every value; the first problem found is returned, naming its key.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        self.check().map_err(|(key, reason)| ConfigError::Invalid {
            origin: origin.to_string(),
            key,
            reason,
        })
    }

    /// The servo period, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.servo.rate_hz).round() as u64
    }

    fn check(&self) -> Result<(), (&'static str, String)> {
        self.check_loop()?;
        self.check_estimator()?;
        self.check_channels()?;
        self.check_device()?;
        self.check_output_and_rt()?;
        self.units.to_units()?;
        self.check_analog()
    }

    /// The estimated channel's counts per revolution and the key that holds it.
    pub fn estimated_counts_per_rev(&self) -> (u32, &'static str) {
        let ch = &self.channels;
        match ch.estimate {
            2 => (ch.ch2_counts_per_rev, "channels.ch2_counts_per_rev"),
            _ => (ch.ch1_counts_per_rev, "channels.ch1_counts_per_rev"),
        }
    }

    fn check_analog(&self) -> Result<(), (&'static str, String)> {
        let a = &self.analog;
        if !a.enabled {
            return Ok(());
        }
        if !a
            .center
            .iter()
            .all(|c| c.is_finite() && (0.0..=4095.0).contains(c))
        {
            return Err(("analog.center", "must lie in 0..=4095 (ADC codes)".into()));
        }
        if !a.amplitude.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(("analog.amplitude", "must be positive (ADC codes)".into()));
        }
        if a.first_quadrant_count > 3 {
            return Err((
                "analog.first_quadrant_count",
                format!("{} is not 0, 1, 2 or 3", a.first_quadrant_count),
            ));
        }
        if !(a.min_radius.is_finite() && (0.0..1.0).contains(&a.min_radius)) {
            return Err((
                "analog.min_radius",
                "must be at least 0 and below 1 (fraction of the amplitude)".into(),
            ));
        }
        if !(a.max_radius_error.is_finite() && a.max_radius_error > 0.0) {
            return Err((
                "analog.max_radius_error",
                "must be positive (fraction of the amplitude)".into(),
            ));
        }
        if !(a.max_disagreement.is_finite()
            && a.max_disagreement > 0.125
            && a.max_disagreement < 0.5)
        {
            return Err((
                "analog.max_disagreement",
                "must lie between 0.125 and 0.5 lines (exclusive)".into(),
            ));
        }
        let (cpr, key) = self.estimated_counts_per_rev();
        if cpr % 4 != 0 {
            return Err((
                key,
                format!("{cpr} counts per revolution is not 4 per line (needed by [analog])"),
            ));
        }
        Ok(())
    }

    fn check_loop(&self) -> Result<(), (&'static str, String)> {
        let l = &self.servo;
        if !(l.rate_hz.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&l.rate_hz)) {
            return Err((
                "loop.rate_hz",
                format!(
                    "{} Hz is out of range ({MIN_RATE_HZ} to {MAX_RATE_HZ} Hz)",
                    number(l.rate_hz)
                ),
            ));
        }
        let period_us = 1e6 / l.rate_hz;
        if f64::from(l.spin_us) >= period_us {
            return Err((
                "loop.spin_us",
                format!(
                    "{} µs is not shorter than the period of {period_us} µs",
                    l.spin_us
                ),
            ));
        }
        if !(l.horizon_us.is_finite() && (0.0..=1e6).contains(&l.horizon_us)) {
            return Err(("loop.horizon_us", "must be between 0 and 1e6 µs".into()));
        }
        if l.stats_every == 0 {
            return Err(("loop.stats_every", "must be at least 1 cycle".into()));
        }
        if l.sync && self.device.backend != Backend::Virtual {
            return Err((
                "loop.sync",
                "the synchronous mode needs device.backend = \"virtual\"".into(),
            ));
        }
        if l.sync_timeout_ms == 0 {
            return Err(("loop.sync_timeout_ms", "must be at least 1 ms".into()));
        }
        if !(l.command_deadline.is_finite() && (0.01..=0.5).contains(&l.command_deadline)) {
            return Err((
                "loop.command_deadline",
                format!(
                    "{} is not a fraction of the period between 0.01 and 0.5",
                    l.command_deadline
                ),
            ));
        }
        Ok(())
    }

    fn check_estimator(&self) -> Result<(), (&'static str, String)> {
        let e = &self.estimator;
        if e.order > estimator::MAX_ORDER {
            return Err((
                "estimator.order",
                format!(
                    "{} is above the highest order {}",
                    e.order,
                    estimator::MAX_ORDER
                ),
            ));
        }
        if e.stamps < e.order + 1 {
            return Err((
                "estimator.stamps",
                format!(
                    "order {} needs at least {} stamps (order + 1), got {}",
                    e.order,
                    e.order + 1,
                    e.stamps
                ),
            ));
        }
        if usize::from(e.stamps) > estimator::MAX_STAMPS {
            return Err((
                "estimator.stamps",
                format!(
                    "{} is more than the {} stamps the estimator keeps",
                    e.stamps,
                    estimator::MAX_STAMPS
                ),
            ));
        }
        if !(e.clock_hz.is_finite() && CLOCK_HZ_RANGE.contains(&e.clock_hz)) {
            return Err((
                "estimator.clock_hz",
                format!(
                    "{} Hz is not a plausible stamp clock ({:e} to {:e} Hz)",
                    number(e.clock_hz),
                    CLOCK_HZ_RANGE.start(),
                    CLOCK_HZ_RANGE.end()
                ),
            ));
        }
        Ok(())
    }

    fn check_channels(&self) -> Result<(), (&'static str, String)> {
        let c = &self.channels;
        if !(1..=2).contains(&c.estimate) {
            return Err(("channels.estimate", format!("{} is not 1 or 2", c.estimate)));
        }
        if c.reference > 2 {
            return Err((
                "channels.reference",
                format!("{} is not 0 (none), 1 or 2", c.reference),
            ));
        }
        if c.reference == c.estimate {
            return Err((
                "channels.reference",
                "must differ from channels.estimate".into(),
            ));
        }
        if !(c.delay_resolution_s.is_finite() && c.delay_resolution_s > 0.0) {
            return Err(("channels.delay_resolution_s", "must be positive".into()));
        }
        if c.ch1_counts_per_rev == 0 || c.ch2_counts_per_rev == 0 {
            return Err((
                "channels.ch1_counts_per_rev",
                "counts per revolution must be at least 1".into(),
            ));
        }
        if c.glitch_counts == 0 {
            return Err(("channels.glitch_counts", "must be at least 1".into()));
        }
        Ok(())
    }

    fn check_device(&self) -> Result<(), (&'static str, String)> {
        let d = &self.device;
        if d.backend == Backend::Vendor && d.vendor.library.is_none() {
            return Err((
                "device.vendor.library",
                "required with device.backend = \"vendor\"".into(),
            ));
        }
        if d.backend == Backend::Vendor && (d.scenario.is_some() || d.sim_device.is_some()) {
            return Err((
                "device.scenario",
                "only the simulated backends (sim, virtual) take a scenario".into(),
            ));
        }
        if d.reconnect_initial_cycles == 0 {
            return Err((
                "device.reconnect_initial_cycles",
                "must be at least 1".into(),
            ));
        }
        if d.reconnect_max_cycles < d.reconnect_initial_cycles {
            return Err((
                "device.reconnect_max_cycles",
                "must not be below device.reconnect_initial_cycles".into(),
            ));
        }
        Ok(())
    }

    fn check_output_and_rt(&self) -> Result<(), (&'static str, String)> {
        let o = &self.output;
        if !(o.limit_volts.is_finite() && o.limit_volts > 0.0 && o.limit_volts <= 10.0) {
            return Err((
                "output.limit_volts",
                format!("{} V is not in (0, 10] V", number(o.limit_volts)),
            ));
        }
        if o.watchdog_cycles == 0 {
            return Err(("output.watchdog_cycles", "must be at least 1 cycle".into()));
        }
        if !(o.watchdog_ms.is_finite() && (0.0..=10_000.0).contains(&o.watchdog_ms)) {
            return Err((
                "output.watchdog_ms",
                format!("{} ms is not between 0 and 10000 ms", o.watchdog_ms),
            ));
        }
        let r = &self.realtime;
        if !(1..=99).contains(&r.priority) {
            return Err((
                "realtime.priority",
                format!("{} is not a SCHED_FIFO priority (1 to 99)", r.priority),
            ));
        }
        if !(-1..=MAX_CPU).contains(&r.cpu) {
            return Err((
                "realtime.cpu",
                format!("{} is not a CPU number (0 to {MAX_CPU}) or -1", r.cpu),
            ));
        }
        if r.prefault_stack_kib > MAX_PREFAULT_STACK_KIB {
            return Err((
                "realtime.prefault_stack_kib",
                format!(
                    "{} KiB is more than {MAX_PREFAULT_STACK_KIB} KiB",
                    r.prefault_stack_kib
                ),
            ));
        }
        self.check_ipc()
    }

    fn check_ipc(&self) -> Result<(), (&'static str, String)> {
        if self.ipc.prefix.is_empty() || self.ipc.prefix.ends_with('/') {
            return Err((
                "ipc.prefix",
                "must be non-empty and not end with '/'".into(),
            ));
        }
        let prefix_len = self.ipc.prefix.len();
        if prefix_len > MAX_PREFIX_BYTES {
            return Err((
                "ipc.prefix",
                format!(
                    "{prefix_len} bytes, more than {MAX_PREFIX_BYTES} (iceoryx2 service names, \
                     `<prefix>/estimate-event` the longest, are at most 255 bytes)"
                ),
            ));
        }
        // iceoryx2 adds `/` when it is missing.
        let root_len = self.ipc.root.trim_end_matches('/').len() + 1;
        if !self.ipc.root.is_empty() && root_len > crate::ipc::MAX_ROOT_BYTES {
            return Err((
                "ipc.root",
                format!(
                    "{root_len} bytes with the final '/', more than {} (iceoryx2 builds paths of \
                     at most 255 bytes on it)",
                    crate::ipc::MAX_ROOT_BYTES
                ),
            ));
        }
        if !self.ipc.root.is_empty() && !Path::new(&self.ipc.root).is_absolute() {
            return Err((
                "ipc.root",
                format!(
                    "{:?} is relative: give an absolute path (or none for iceoryx2's default)",
                    crate::excerpt::cut(&self.ipc.root, 80)
                ),
            ));
        }
        Ok(())
    }
}

impl Default for DeviceSection {
    fn default() -> Self {
        DeviceSection {
            backend: Backend::Sim,
            scenario: None,
            sim_device: None,
            reconnect_initial_cycles: 1,
            reconnect_max_cycles: 1000,
            vendor: VendorSection::default(),
        }
    }
}
