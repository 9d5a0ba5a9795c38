//! The servo loop: wake, command, freeze, fit, publish, account. Nothing in
//! [`ServoLoop::run_cycle`] allocates, locks, logs or makes a syscall beyond the device,
//! the clock and the publisher.
//!
//! One concept per file: [`settings`] (what the loop takes from the configuration),
//! [`cycle`] (the cycle itself), [`command`] and [`command_watchdog`] (the command it
//! writes), [`link`] (the device calls, reconnect and back-off), [`estimate`] (decode and
//! fit), [`raw`] (the raw snapshot), [`timing`] (latency, compute time, overruns),
//! [`stats`] (counters and statistics). This file holds the loop's state and its set-up.

use std::sync::atomic::AtomicU64;
use std::sync::Arc;

use crossbeam_channel::Sender;
use estimator::{AnalogInterpolator, RegisterDecoder, TimeStampEstimator};

use crate::device::{Device, DeviceError, Snapshot};
use crate::episode::Episode;
use crate::events::Event;
use crate::histogram::LatencyHistogram;
use crate::model::LiveModel;
use crate::publisher::Publisher;
use crate::record::RecordStatus;
use crate::timer::Timer;
use ::model::OperatingTracker;
use command::DacState;
use command_watchdog::CommandWatchdog;
use link::Link;
use shm_schema::{EstimateSample, FLAG_RT_NOT_OBTAINED};
use timing::CycleTiming;

mod command;
mod command_watchdog;
mod cycle;
mod estimate;
mod link;
mod raw;
mod settings;
mod stats;
mod timing;

#[cfg(test)]
mod fake;

pub use settings::LoopSettings;
pub use stats::Counters;

/// What one cycle did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleOutcome {
    /// The sample published.
    pub sample: EstimateSample,
    /// Whether the device answered.
    pub device_ok: bool,
}

/// The servo loop over a device `D`, a publisher `P` and a timer `T`.
pub struct ServoLoop<D, P, T> {
    s: LoopSettings,
    device: D,
    publisher: P,
    timer: T,
    events: Option<Sender<Event>>,
    model: Option<ModelState>,
    // Boxed: the calibration table is a fixed array of 8 KiB.
    analog: Option<Box<AnalogInterpolator>>,
    estimator: TimeStampEstimator<{ estimator::MAX_STAMPS }>,
    decoders: [RegisterDecoder; 2],
    snapshot: Snapshot,
    start_ns: u64,
    next_cycle: u64,
    sequence: u64,
    raw_sequence: u64,
    stats_sequence: u64,
    pending_flags: u32,
    rt_flags: u32,
    link: Link,
    watchdog: CommandWatchdog,
    dac: DacState,
    last_position: f64,
    last_count: Option<i64>,
    last_freeze_ticks: Option<u64>,
    last_velocity: f64,
    glitching: Episode,
    time_stuck: Episode,
    not_finite: Episode,
    newest_stamp_count: Option<i64>,
    last_published_cycle: Option<u64>,
    counters: Counters,
    timing: CycleTiming,
    progress: Arc<AtomicU64>,
    started: bool,
    freeze_ns: u64,
    raw_counts: [i64; 2],
    raw_new: [u8; 2],
    raw_freeze_ticks: u64,
    /// Simulated backends, with file output: the true positions read right at the freeze.
    freeze_truth: Option<[f64; 2]>,
    /// The daemon's recorder's figures, for the statistics (`None`: no `[record]`).
    record: Option<Arc<RecordStatus>>,
}

impl<D, P, T> std::fmt::Debug for ServoLoop<D, P, T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServoLoop")
            .field("settings", &self.s)
            .field("next_cycle", &self.next_cycle)
            .field("counters", &self.counters)
            .finish_non_exhaustive()
    }
}

/// A model applied live: its corrections and the operating condition they need.
#[derive(Clone, Debug)]
struct ModelState {
    model: LiveModel,
    operating: OperatingTracker,
    /// The first freeze's tick: the time origin of the drift's trend (replay's is the
    /// recording's first freeze).
    origin: Option<u64>,
    /// The stamp clock's nominal frequency, Hz (replay takes the recording's `clock_hz`).
    clock_hz: f64,
}

/// Why the loop could not start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LoopError {
    /// The fit configuration is invalid.
    #[error("estimator: {0}")]
    Estimator(estimator::EstimatorError),
    /// The device could not be configured.
    #[error("device: {0}")]
    Device(DeviceError),
}

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// A loop over `device`, configured to the settings `s` (trigger modes written, DAC at
    /// 0 V). Everything the loop needs is allocated here.
    pub fn new(s: LoopSettings, mut device: D, publisher: P, timer: T) -> Result<Self, LoopError> {
        let estimator = TimeStampEstimator::new(s.fit).map_err(LoopError::Estimator)?;
        device.configure(&s.setup).map_err(LoopError::Device)?;
        device.write_dac(0.0).map_err(LoopError::Device)?;
        Ok(ServoLoop {
            s,
            device,
            publisher,
            timer,
            events: None,
            model: None,
            analog: None,
            estimator,
            decoders: [RegisterDecoder::new(); 2],
            snapshot: Snapshot::default(),
            start_ns: 0,
            next_cycle: 0,
            sequence: 0,
            raw_sequence: 0,
            stats_sequence: 0,
            pending_flags: 0,
            rt_flags: 0,
            link: Link::Up,
            watchdog: CommandWatchdog::new(s.watchdog_timeout_ns),
            dac: DacState::ZERO,
            last_position: 0.0,
            last_count: None,
            last_freeze_ticks: None,
            last_velocity: 0.0,
            glitching: Episode::default(),
            time_stuck: Episode::default(),
            not_finite: Episode::default(),
            newest_stamp_count: None,
            last_published_cycle: None,
            counters: Counters::default(),
            timing: CycleTiming::new(),
            progress: Arc::new(AtomicU64::new(0)),
            started: false,
            freeze_ns: 0,
            raw_counts: [0; 2],
            raw_new: [0; 2],
            raw_freeze_ticks: 0,
            freeze_truth: None,
            record: None,
        })
    }

    /// Publishes the figures of the daemon's recorder (written off the loop) in the
    /// statistics.
    pub fn with_record_status(mut self, status: Arc<RecordStatus>) -> Self {
        self.record = Some(status);
        self
    }

    /// Sends events to the housekeeping thread through `tx` (bounded; full means dropped
    /// and counted).
    pub fn with_events(mut self, tx: Sender<Event>) -> Self {
        self.events = Some(tx);
        self
    }

    /// Applies the corrections of `model` to every estimate (stamps, cell, dynamic
    /// corrections, delay) and runs the fit on the model's stamp clock (clock drift). Its
    /// history of the operating condition is allocated here.
    pub fn with_model(mut self, model: LiveModel) -> Result<Self, LoopError> {
        let mut fit = self.s.fit;
        let clock_hz = self.model.as_ref().map_or(fit.clock_hz, |m| m.clock_hz);
        fit.clock_hz = model.corrections().clock_hz(clock_hz);
        self.estimator = TimeStampEstimator::new(fit).map_err(LoopError::Estimator)?;
        self.s.fit = fit;
        let servo_hz = 1e9 / self.s.period_ns as f64;
        let operating = OperatingTracker::new(servo_hz, model.backlash_lag_s());
        self.model = Some(ModelState { model, operating, origin: None, clock_hz });
        Ok(self)
    }

    /// Runs `analog` on the estimated channel every cycle: the device reads ADC inputs 1
    /// and 2 at each freeze, and every sample carries the interpolated position
    /// (`analog_*` fields). Allocated here.
    pub fn with_analog(mut self, analog: AnalogInterpolator) -> Self {
        self.device.set_read_adc(true);
        self.analog = Some(Box::new(analog));
        self
    }

    /// The analog interpolator, if any.
    pub fn analog(&self) -> Option<&AnalogInterpolator> {
        self.analog.as_deref()
    }

    /// The model applied, if any.
    pub fn model(&self) -> Option<&LiveModel> {
        self.model.as_ref().map(|m| &m.model)
    }

    /// Marks every sample with [`FLAG_RT_NOT_OBTAINED`] when `obtained` is false.
    pub fn with_realtime(mut self, obtained: bool) -> Self {
        self.rt_flags = if obtained { 0 } else { FLAG_RT_NOT_OBTAINED };
        self
    }

    /// The counter of published samples, for a watchdog outside the loop.
    pub fn progress(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.progress)
    }

    /// The counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Wake-up latency histogram.
    pub fn latency(&self) -> &LatencyHistogram {
        &self.timing.latency
    }

    /// Compute-time histogram.
    pub fn compute(&self) -> &LatencyHistogram {
        &self.timing.compute
    }

    /// The publisher.
    pub fn publisher(&self) -> &P {
        &self.publisher
    }

    /// The publisher, mutably.
    pub fn publisher_mut(&mut self) -> &mut P {
        &mut self.publisher
    }

    /// The device.
    pub fn device(&self) -> &D {
        &self.device
    }

    /// The device, mutably.
    pub fn device_mut(&mut self) -> &mut D {
        &mut self.device
    }

    /// The settings.
    pub fn settings(&self) -> &LoopSettings {
        &self.s
    }
}

/// Queues `event` for the housekeeping thread without blocking; `false` when the queue was
/// full (the event is dropped and counted).
fn send(events: &Option<Sender<Event>>, counters: &mut Counters, event: Event) -> bool {
    if let Some(tx) = events {
        if tx.try_send(event).is_err() {
            counters.events_dropped += 1;
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::fake::FakeDevice;
    use super::*;
    use crate::publisher::MemoryPublisher;
    use crate::timer::VirtualTimer;

    #[test]
    fn a_device_that_cannot_be_configured_is_refused() {
        let device = FakeDevice { fail: true, ..FakeDevice::default() };
        let result = ServoLoop::new(
            LoopSettings::default(),
            device,
            MemoryPublisher::new(4),
            VirtualTimer::new(),
        );
        assert!(matches!(result, Err(LoopError::Device(_))));
    }

    #[test]
    fn an_invalid_fit_is_refused() {
        let mut s = LoopSettings::default();
        s.fit.stamps = 0;
        let result =
            ServoLoop::new(s, FakeDevice::default(), MemoryPublisher::new(4), VirtualTimer::new());
        assert!(matches!(result, Err(LoopError::Estimator(_))));
    }
}
