//! The servo loop: wake, command, freeze, fit, publish, account. Nothing in
//! [`ServoLoop::run_cycle`] allocates, locks, logs or makes a syscall beyond the device,
//! the clock and the publisher.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::Sender;
use estimator::{
    lines_to_counts, AnalogFlags, AnalogInterpolator, Estimate, FitConfig, Flags,
    PositionEstimator, RegisterDecoder, Sample, TimeStampEstimator, Transition, TriggerMode,
    REGISTER_DEPTH,
};
use microgiant::{STATUS_ENABLE, STATUS_OVERRUN};

use crate::command_watchdog::{window_cycles, CommandWatchdog, Decision};
use crate::config::{Backend, Config, StorageMode};
use crate::device::{ChannelSetup, Device, DeviceError, Snapshot};
use crate::episode::{Edge, Episode};
use crate::events::{CycleRecord, Event, StatsSummary};
use crate::histogram::LatencyHistogram;
use crate::model::estimator_operating;
use crate::model::LiveModel;
use crate::publisher::Publisher;
use crate::recorder::RecordStatus;
use crate::samples::{
    latency_bucket, Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality,
    Stats, COMMAND_ENABLE, COMMAND_ZERO, DAEMON_FLAGS_MASK, FLAG_DEADLINE_MISSED,
    FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED, FLAG_GLITCH, FLAG_LOST_STAMPS, FLAG_NOT_FINITE,
    FLAG_NO_CONTROLLER, FLAG_OUTPUT_CLAMPED, FLAG_PREDICTED, FLAG_RT_NOT_OBTAINED, FLAG_STOPPING,
    FLAG_TIME_STUCK, FLAG_WATCHDOG_TRIPPED, LATENCY_BUCKETS, NO_AGE, NO_CYCLE, TRIGGER_DELAY,
    TRIGGER_NORMAL, TRIGGER_SKIP,
};
use crate::timer::Timer;
use ::model::OperatingTracker;

/// Everything the loop needs from the configuration, copied once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSettings {
    /// Servo period, ns.
    pub period_ns: u64,
    /// Prediction horizon, device ticks.
    pub horizon_ticks: u64,
    /// Statistics every this many cycles.
    pub stats_every: u32,
    /// Stop after this many cycles (0: no limit).
    pub max_cycles: u64,
    /// Wait for each cycle's command (synchronous lockstep).
    pub sync: bool,
    /// Longest wait in synchronous mode.
    pub sync_timeout: Duration,
    /// The estimator's fit.
    pub fit: FitConfig,
    /// Estimated channel index (0 or 1).
    pub estimate_channel: usize,
    /// Reference channel index, if any.
    pub reference_channel: Option<usize>,
    /// Trigger mode of both channels (the estimated one as configured, the reference in
    /// normal mode).
    pub setup: [ChannelSetup; 2],
    /// Count change per cycle above which a glitch is flagged.
    pub glitch_counts: u64,
    /// Output limit, volts.
    pub limit_volts: f64,
    /// Command watchdog window, cycles (the longer of `output.watchdog_cycles` and
    /// `output.watchdog_ms`).
    pub watchdog_cycles: u32,
    /// Same-cycle command: wait for the answer to each estimate until the command deadline
    /// and write it in the same cycle.
    pub same_cycle: bool,
    /// Same-cycle command: the deadline, ns after the cycle's deadline (less than half the
    /// period).
    pub command_deadline_ns: u64,
    /// First reconnect back-off, cycles.
    pub reconnect_initial_cycles: u32,
    /// Longest reconnect back-off, cycles.
    pub reconnect_max_cycles: u32,
    /// Send a [`Event::Cycle`] each cycle (file output).
    pub record_cycles: bool,
}

impl LoopSettings {
    /// The loop settings of a validated configuration.
    pub fn from_config(c: &Config) -> Self {
        let ch = &c.channels;
        let delay_ticks = (f64::from(ch.skip_delay) * ch.delay_resolution_s * c.estimator.clock_hz)
            .round() as u64;
        let mode = match ch.mode {
            StorageMode::Normal => TriggerMode::Normal,
            StorageMode::Skip => TriggerMode::Skip(u32::from(ch.skip_delay)),
            StorageMode::Delay => TriggerMode::Delay(delay_ticks),
        };
        let estimate_channel = usize::from(ch.estimate - 1);
        let mut setup = [ChannelSetup::default(); 2];
        setup[estimate_channel] = ChannelSetup {
            mode,
            delay_units: ch.skip_delay,
        };
        let period_ns = c.period_ns();
        let command_deadline_ns = (c.servo.command_deadline * period_ns as f64).round() as u64;
        // Predicting to the DAC write: one period later in the next-cycle mode, the command
        // deadline in the same-cycle mode (the latest the answer is written).
        let to_dac_ns = match (c.servo.horizon_to_dac, c.servo.same_cycle) {
            (false, _) => 0,
            (true, false) => period_ns,
            (true, true) => command_deadline_ns,
        };
        let horizon_s = c.servo.horizon_us * 1e-6 + to_dac_ns as f64 * 1e-9;
        LoopSettings {
            period_ns,
            horizon_ticks: (horizon_s * c.estimator.clock_hz).round() as u64,
            stats_every: c.servo.stats_every,
            max_cycles: c.servo.max_cycles,
            sync: c.servo.sync && c.device.backend == Backend::Virtual,
            sync_timeout: Duration::from_millis(u64::from(c.servo.sync_timeout_ms)),
            fit: FitConfig {
                adaptive: c.estimator.adaptive,
                order: c.estimator.order,
                stamps: c.estimator.stamps,
                clock_hz: c.estimator.clock_hz,
                mode,
            },
            estimate_channel,
            reference_channel: (ch.reference > 0).then(|| usize::from(ch.reference - 1)),
            setup,
            glitch_counts: u64::from(ch.glitch_counts),
            limit_volts: c.output.limit_volts,
            watchdog_cycles: window_cycles(
                c.output.watchdog_cycles,
                c.output.watchdog_ms,
                period_ns,
            ),
            same_cycle: c.servo.same_cycle,
            command_deadline_ns,
            reconnect_initial_cycles: c.device.reconnect_initial_cycles,
            reconnect_max_cycles: c.device.reconnect_max_cycles,
            record_cycles: c.record.dir.is_some(),
        }
    }
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings::from_config(&Config::default())
    }
}

/// Counters of the loop's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Cycles run.
    pub cycles: u64,
    /// Deadlines missed.
    pub overruns: u64,
    /// Cycles with a device error.
    pub device_errors: u64,
    /// Successful reconnects.
    pub reconnects: u64,
    /// Cycles with the watchdog tripped.
    pub watchdog_cycles: u64,
    /// Times the watchdog tripped.
    pub watchdog_trips: u64,
    /// Cycles whose command was late (held, or answering an older estimate), not tripped.
    pub commands_late: u64,
    /// Cycles whose command answered the same cycle's estimate (same-cycle mode).
    pub commands_same_cycle: u64,
    /// Cycles with lost stamps.
    pub lost_stamp_cycles: u64,
    /// Glitches.
    pub glitches: u64,
    /// Failed publishes.
    pub publish_errors: u64,
    /// Events dropped because the housekeeping queue was full.
    pub events_dropped: u64,
}

/// What one cycle did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleOutcome {
    /// The sample published.
    pub sample: EstimateSample,
    /// Whether the device answered.
    pub device_ok: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Link {
    Up,
    Down { retry_at: u64, backoff: u32 },
}

/// What is on the DAC: the voltage, the cycle its command answered, when it was written.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DacState {
    volts: f64,
    cycle: u64,
    written_ns: u64,
}

impl DacState {
    const ZERO: DacState = DacState {
        volts: 0.0,
        cycle: NO_CYCLE,
        written_ns: 0,
    };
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
    latency: LatencyHistogram,
    compute: LatencyHistogram,
    progress: Arc<AtomicU64>,
    started: bool,
    freeze_ns: u64,
    raw_counts: [i64; 2],
    raw_new: [u8; 2],
    raw_freeze_ticks: u64,
    latency_sum_ns: u64,
    compute_sum_ns: u64,
    wake_histogram: [u64; LATENCY_BUCKETS],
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
            watchdog: CommandWatchdog::new(s.watchdog_cycles),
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
            latency: LatencyHistogram::new(),
            compute: LatencyHistogram::new(),
            progress: Arc::new(AtomicU64::new(0)),
            started: false,
            freeze_ns: 0,
            raw_counts: [0; 2],
            raw_new: [0; 2],
            raw_freeze_ticks: 0,
            latency_sum_ns: 0,
            compute_sum_ns: 0,
            wake_histogram: [0; LATENCY_BUCKETS],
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
        fit.clock_hz = model.corrections().clock_hz(self.s.fit.clock_hz);
        self.estimator = TimeStampEstimator::new(fit).map_err(LoopError::Estimator)?;
        self.s.fit = fit;
        let servo_hz = 1e9 / self.s.period_ns as f64;
        let operating = OperatingTracker::new(servo_hz, model.backlash_lag_s());
        self.model = Some(ModelState { model, operating });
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
        &self.latency
    }

    /// Compute-time histogram.
    pub fn compute(&self) -> &LatencyHistogram {
        &self.compute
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

    /// Runs cycles until `stop` is set or `max_cycles` have run.
    pub fn run(&mut self, stop: &AtomicBool) {
        while !stop.load(Ordering::Relaxed) {
            if self.s.max_cycles > 0 && self.counters.cycles >= self.s.max_cycles {
                return;
            }
            self.run_cycle();
        }
    }

    /// Sets the DAC to 0 V, reads it back and publishes a last sample flagged
    /// [`FLAG_STOPPING`](crate::FLAG_STOPPING) with the voltage read back: the last thing
    /// before exit.
    pub fn safe_stop(&mut self) -> Result<f64, DeviceError> {
        let result = self
            .device
            .write_dac(0.0)
            .and_then(|()| self.device.read_dac());
        let mut sample = self.failed_sample(self.next_cycle);
        sample.flags |= FLAG_STOPPING | self.rt_flags;
        if result.is_err() {
            sample.flags |= FLAG_DEVICE_ERROR;
        }
        sample.command_volts = *result.as_ref().unwrap_or(&0.0);
        sample.command_cycle = NO_CYCLE;
        sample.sequence = self.sequence;
        sample.freeze_ns = self.timer.now_ns();
        sample.publish_ns = sample.freeze_ns;
        if self.publisher.publish_estimate(&sample).is_err() {
            self.counters.publish_errors += 1;
        }
        self.sequence += 1;
        result
    }

    /// Runs one cycle: waits for its deadline, applies the command, freezes, estimates and
    /// publishes. In the same-cycle mode it freezes, estimates and publishes first, then
    /// waits (at most until the command deadline) for the answer to this estimate and
    /// writes it.
    pub fn run_cycle(&mut self) -> CycleOutcome {
        if !self.started {
            self.started = true;
            self.start_ns = self.timer.now_ns();
        }
        let cycle = self.next_cycle;
        let deadline = self.start_ns + cycle * self.s.period_ns;
        let wake = self.timer.wait_until(deadline);
        self.device.set_virtual_time(wake - self.start_ns);
        let latency_ns = wake.saturating_sub(deadline);
        self.latency.record(latency_ns);
        self.latency_sum_ns += latency_ns;
        self.wake_histogram[latency_bucket(latency_ns as i64)] += 1;

        let mut flags = core::mem::take(&mut self.pending_flags) | self.rt_flags;
        let device_ok = if self.s.same_cycle {
            self.link_ready(cycle, &mut flags) && self.freeze(cycle, &mut flags)
        } else {
            let expected = self.last_published_cycle;
            let (volts, answered) = self.command(cycle, expected, None, &mut flags);
            self.link_ready(cycle, &mut flags)
                && self.write_dac(cycle, volts, answered, &mut flags)
                && self.freeze(cycle, &mut flags)
        };
        let mut sample = if device_ok {
            self.process_snapshot(cycle, self.dac.volts, &mut flags)
        } else {
            self.failed_sample(cycle)
        };
        sample.flags |= flags;
        if self.s.horizon_ticks > 0 && device_ok {
            sample.flags |= FLAG_PREDICTED;
        }
        sample.wake_latency_ns = latency_ns as i64;
        let dac = if device_ok { self.dac } else { DacState::ZERO };
        sample.command_volts = dac.volts;
        sample.command_cycle = dac.cycle;
        sample.command_ns = dac.written_ns;
        let command_deadline = deadline + self.s.command_deadline_ns;
        if self.s.same_cycle {
            sample.command_deadline_ns = command_deadline;
        }
        self.publish(cycle, &mut sample, device_ok);
        if self.s.same_cycle {
            self.answer_same_cycle(cycle, command_deadline);
        }
        self.account(cycle, wake);
        CycleOutcome { sample, device_ok }
    }

    /// Same-cycle mode, after the publish: waits for the answer to `cycle` until
    /// `command_deadline` (never longer: the rest of the cycle is bounded work), and writes
    /// it, or the fallback the watchdog picks. Its flags go with the next sample, the first
    /// to see this voltage on the DAC.
    fn answer_same_cycle(&mut self, cycle: u64, command_deadline: u64) {
        let answer = self.await_answer(cycle, command_deadline);
        let mut flags = 0;
        let (volts, answered) = self.command(cycle, Some(cycle), Some(answer), &mut flags);
        if self.link == Link::Up {
            let now = self.timer.now_ns();
            self.device
                .set_virtual_time(now.saturating_sub(self.start_ns));
            self.write_dac(cycle, volts, answered, &mut flags);
        }
        self.pending_flags |= flags;
    }

    /// The newest command received until `until_ns` or until one answers `cycle`. In the
    /// synchronous (lockstep) mode the wait is the lockstep's instead.
    fn await_answer(&mut self, cycle: u64, until_ns: u64) -> Option<Command> {
        if !self.publisher.controller_attached() {
            return self.publisher.take_latest_command();
        }
        if self.s.sync {
            return self.publisher.wait_command(cycle, self.s.sync_timeout);
        }
        let mut newest = None;
        loop {
            if let Some(c) = self.publisher.take_latest_command() {
                newest = Some(c);
                if c.cycle_answered >= cycle {
                    return newest;
                }
            }
            if self.timer.now_ns() >= until_ns {
                return newest;
            }
            self.timer.pause(until_ns);
        }
    }

    /// The voltage to write for `cycle` (next-cycle mode: taken from the publisher here;
    /// same-cycle mode: `answer`, awaited), after the watchdog and the output limit.
    /// `expected` is the cycle an on-time command answers. Returns the voltage and the
    /// cycle its command answered.
    fn command(
        &mut self,
        cycle: u64,
        expected: Option<u64>,
        answer: Option<Option<Command>>,
        flags: &mut u32,
    ) -> (f64, u64) {
        let attached = self.publisher.controller_attached();
        let fresh = match answer {
            Some(a) => a,
            None => match (self.s.sync, expected) {
                (true, Some(answering)) if attached => {
                    self.publisher.wait_command(answering, self.s.sync_timeout)
                }
                _ => self.publisher.take_latest_command(),
            },
        };
        let (volts, answered) = match self.watchdog.step(attached, fresh, expected) {
            Decision::NoController => {
                *flags |= FLAG_NO_CONTROLLER;
                (0.0, NO_CYCLE)
            }
            Decision::Waiting => (0.0, NO_CYCLE),
            Decision::Tripped { new } => {
                *flags |= FLAG_WATCHDOG_TRIPPED;
                self.counters.watchdog_cycles += 1;
                if new {
                    self.counters.watchdog_trips += 1;
                    send(
                        &self.events,
                        &mut self.counters,
                        Event::WatchdogTripped { cycle },
                    );
                }
                (0.0, NO_CYCLE)
            }
            Decision::Apply {
                command,
                late,
                cleared,
            } => {
                if cleared {
                    send(
                        &self.events,
                        &mut self.counters,
                        Event::WatchdogCleared { cycle },
                    );
                }
                if late {
                    self.counters.commands_late += 1;
                } else if command.cycle_answered == cycle {
                    self.counters.commands_same_cycle += 1;
                }
                (self.limit(&command, flags), command.cycle_answered)
            }
        };
        (volts, answered)
    }

    /// The command's voltage within the output limit (0 V unless enabled, NaN as 0 V).
    fn limit(&self, c: &Command, flags: &mut u32) -> f64 {
        let limit = self.s.limit_volts;
        let enabled = c.flags & COMMAND_ENABLE != 0 && c.flags & COMMAND_ZERO == 0;
        let asked = if enabled { c.volts } else { 0.0 };
        let volts = if asked.is_nan() { 0.0 } else { asked };
        let clamped = volts.clamp(-limit, limit);
        if clamped.to_bits() != asked.to_bits() {
            *flags |= FLAG_OUTPUT_CLAMPED;
        }
        clamped
    }

    /// Whether the device link is up (reconnecting with back-off when it is down).
    fn link_ready(&mut self, cycle: u64, flags: &mut u32) -> bool {
        if let Link::Down { retry_at, backoff } = self.link {
            if cycle < retry_at {
                *flags |= FLAG_DEVICE_ERROR;
                return false;
            }
            if !self.try_reconnect(cycle, backoff, flags) {
                return false;
            }
        }
        true
    }

    /// Writes `volts` (answering cycle `answered`) to the DAC; on failure the link goes down.
    fn write_dac(&mut self, cycle: u64, volts: f64, answered: u64, flags: &mut u32) -> bool {
        match self.device.write_dac(volts) {
            Ok(()) => {
                self.dac = DacState {
                    volts,
                    cycle: answered,
                    written_ns: self.timer.now_ns(),
                };
                true
            }
            Err(error) => {
                self.device_failed(cycle, error, flags);
                false
            }
        }
    }

    /// Freezes and reads the device; on failure the link goes down.
    fn freeze(&mut self, cycle: u64, flags: &mut u32) -> bool {
        self.freeze_ns = self.timer.now_ns();
        let result = self.device.freeze_read(&mut self.snapshot);
        if self.s.record_cycles {
            // The truth of this freeze, not of some later instant (the sim runs on).
            self.freeze_truth = self.device.truth();
        }
        match result {
            Ok(()) => true,
            Err(error) => {
                self.device_failed(cycle, error, flags);
                false
            }
        }
    }

    fn device_failed(&mut self, cycle: u64, error: DeviceError, flags: &mut u32) {
        // Safe output first; if even that fails the reconnect path retries it.
        let _ = self.device.write_dac(0.0);
        self.dac = DacState::ZERO;
        let backoff = self.s.reconnect_initial_cycles;
        self.link = Link::Down {
            retry_at: cycle + u64::from(backoff),
            backoff,
        };
        self.counters.device_errors += 1;
        *flags |= FLAG_DEVICE_ERROR;
        send(
            &self.events,
            &mut self.counters,
            Event::DeviceError { cycle, error },
        );
    }

    fn try_reconnect(&mut self, cycle: u64, backoff: u32, flags: &mut u32) -> bool {
        let result = self
            .device
            .reconnect()
            .and_then(|()| self.device.configure(&self.s.setup))
            .and_then(|()| self.device.write_dac(0.0));
        if result.is_ok() {
            self.link = Link::Up;
            self.dac = DacState::ZERO;
            self.decoders = [RegisterDecoder::new(); 2];
            self.estimator.reset();
            if let Some(m) = &mut self.model {
                m.operating.reset();
            }
            if let Some(a) = &mut self.analog {
                a.reset();
            }
            self.last_count = None;
            self.last_freeze_ticks = None;
            self.newest_stamp_count = None;
            self.counters.reconnects += 1;
            *flags |= FLAG_DEVICE_RECONNECTED;
            send(
                &self.events,
                &mut self.counters,
                Event::Reconnected { cycle },
            );
            return true;
        }
        let next = backoff.saturating_mul(2).min(self.s.reconnect_max_cycles);
        self.link = Link::Down {
            retry_at: cycle + u64::from(next),
            backoff: next,
        };
        self.counters.device_errors += 1;
        *flags |= FLAG_DEVICE_ERROR;
        send(
            &self.events,
            &mut self.counters,
            Event::ReconnectFailed {
                cycle,
                backoff_cycles: next,
            },
        );
        false
    }

    /// Decodes the snapshot, feeds the estimator and estimates (`volts`: this cycle's
    /// command, for the model's operating condition).
    fn process_snapshot(&mut self, cycle: u64, volts: f64, flags: &mut u32) -> EstimateSample {
        let ch = self.s.estimate_channel;
        let regs = self.snapshot.channels[ch];
        let dec = &mut self.decoders[ch];
        let freeze_ticks = dec.unwrap_time(self.snapshot.system_time).unwrap_or(0);
        let mut new = [Transition::default(); REGISTER_DEPTH];
        let decoded = dec.decode(&regs.pairs, &mut new);
        let count = dec.unwrap_count(regs.counter);
        let n = match decoded {
            Ok(d) => {
                if d.overflow {
                    // Transitions were lost before these: never fit across the loss (the
                    // recording marks it `gap = 1`, and the replay restarts there too).
                    self.estimator.reset();
                }
                d.new
            }
            Err(_) => {
                *flags |= FLAG_GLITCH;
                0
            }
        };
        if regs.status & STATUS_OVERRUN != 0 {
            *flags |= FLAG_LOST_STAMPS;
            self.counters.lost_stamp_cycles += 1;
        }
        for tr in new.iter().take(n) {
            if self.estimator.push(*tr).is_err() {
                *flags |= FLAG_GLITCH;
            }
        }
        self.detect_glitch(cycle, count, &new[..n], flags);
        let reference_count = self.s.reference_channel.map_or(0, |r| {
            self.decoders[r].unwrap_count(self.snapshot.channels[r].counter)
        });
        self.raw_counts = [0; 2];
        self.raw_counts[ch] = count;
        if let Some(r) = self.s.reference_channel {
            self.raw_counts[r] = reference_count;
        }
        self.raw_new = [0; 2];
        self.raw_new[ch] = n as u8;
        self.raw_freeze_ticks = freeze_ticks;
        let e = self.checked_estimate(cycle, freeze_ticks, count, volts, flags);
        self.last_position = e.position;
        let mut sample = EstimateSample {
            cycle,
            freeze_ticks,
            position: e.position,
            velocity: e.velocity,
            acceleration: e.acceleration,
            count,
            reference_count,
            reference_valid: u8::from(self.s.reference_channel.is_some()),
            quality: SampleQuality {
                residual: e.quality.residual,
                age_ticks: e.quality.age,
                stamps_used: e.quality.stamps_used,
                order: e.quality.order,
                _reserved: [0; 6],
            },
            flags: e.quality.flags.bits(),
            ..EstimateSample::default()
        };
        self.interpolate(count, &mut sample);
        sample
    }

    /// The estimate, never silently wrong: a freeze time that did not advance (a stuck
    /// system-time register) gives the plain count with the last velocity, flagged
    /// [`FLAG_TIME_STUCK`]; a non-finite estimate gives the plain count at rest, flagged
    /// [`FLAG_NOT_FINITE`]. Each is reported once per episode.
    fn checked_estimate(
        &mut self,
        cycle: u64,
        freeze_ticks: u64,
        count: i64,
        volts: f64,
        flags: &mut u32,
    ) -> Estimate {
        let stuck = self.last_freeze_ticks.is_some_and(|t| freeze_ticks <= t);
        self.last_freeze_ticks = Some(
            self.last_freeze_ticks
                .map_or(freeze_ticks, |t| t.max(freeze_ticks)),
        );
        let edge = self.time_stuck.observe(stuck);
        self.report(
            edge,
            cycle,
            |cycle| Event::TimeStuck { cycle },
            |cycle, cycles| Some(Event::TimeStuckEnded { cycle, cycles }),
        );
        let mut e = if stuck {
            *flags |= FLAG_TIME_STUCK;
            // The stamps still are right, but the time to extrapolate to is not: the count
            // is all there is; the last velocity is the best guess of the motion.
            let mut e = Estimate::from_count(count, Flags::NO_STAMPS);
            e.velocity = self.last_velocity;
            e
        } else {
            self.estimate(
                Sample {
                    t: freeze_ticks,
                    count,
                    horizon: self.s.horizon_ticks,
                },
                volts,
            )
        };
        let finite = e.position.is_finite() && e.velocity.is_finite() && e.acceleration.is_finite();
        let edge = self.not_finite.observe(!finite);
        self.report(edge, cycle, |cycle| Event::NotFinite { cycle }, |_, _| None);
        if !finite {
            *flags |= FLAG_NOT_FINITE;
            e = Estimate::from_count(count, Flags::NO_STAMPS | Flags::NO_VELOCITY);
        }
        self.last_velocity = e.velocity;
        e
    }

    /// Sends the event of an episode's edge, if it has one.
    fn report(
        &mut self,
        edge: Edge,
        cycle: u64,
        began: impl Fn(u64) -> Event,
        ended: impl Fn(u64, u64) -> Option<Event>,
    ) {
        let event = match edge {
            Edge::Same => None,
            Edge::Began => Some(began(cycle)),
            Edge::Ended { cycles } => ended(cycle, cycles),
        };
        if let Some(event) = event {
            send(&self.events, &mut self.counters, event);
        }
    }

    /// The analog interpolation of this freeze's ADC samples, into `sample`.
    #[inline]
    fn interpolate(&mut self, count: i64, sample: &mut EstimateSample) {
        let Some(a) = &mut self.analog else {
            return;
        };
        let e = a.update(self.snapshot.adc, count);
        let k = a.config().first_quadrant_count;
        sample.analog_position = lines_to_counts(e.position, k);
        sample.analog_rough = lines_to_counts(e.rough, k);
        sample.analog_flags = e.flags.bits();
        sample.analog_enabled = 1;
    }

    /// The estimate for `sample`, with the model's corrections when there is one; then the
    /// model's operating history takes this cycle (its estimate and `volts`).
    #[inline]
    fn estimate(&mut self, sample: Sample, volts: f64) -> Estimate {
        let Some(m) = &mut self.model else {
            return self.estimator.estimate(sample);
        };
        let op = estimator_operating(&m.operating);
        let e = self
            .estimator
            .estimate_corrected(sample, m.model.corrections(), &op);
        // The raw velocity, so the corrections do not feed on themselves.
        let raw = m.model.corrections().uncorrected_velocity(&op, e.velocity);
        m.operating.observe(raw, volts);
        e
    }

    /// A count jump beyond the glitch limit, or (normal mode, where every transition is
    /// stamped) a counter that disagrees with the newest stamp's count.
    fn detect_glitch(&mut self, cycle: u64, count: i64, new: &[Transition], flags: &mut u32) {
        let jumped = self
            .last_count
            .is_some_and(|last| count.abs_diff(last) > self.s.glitch_counts);
        if let Some(t) = new.last() {
            self.newest_stamp_count = Some(t.count);
        }
        let unstamped = self.s.fit.mode == TriggerMode::Normal
            && self.newest_stamp_count.is_some_and(|c| c != count);
        self.last_count = Some(count);
        let glitched = jumped || unstamped;
        if glitched {
            *flags |= FLAG_GLITCH;
            self.counters.glitches += 1;
        }
        // A stuck counter glitches every cycle: one event at each end of the episode.
        let edge = self.glitching.observe(glitched);
        self.report(
            edge,
            cycle,
            |cycle| Event::Glitch { cycle },
            |cycle, cycles| Some(Event::GlitchEnded { cycle, cycles }),
        );
    }

    /// The sample of a cycle without a device: last position, no motion.
    fn failed_sample(&mut self, cycle: u64) -> EstimateSample {
        EstimateSample {
            cycle,
            // Time never goes back in the stream: the last freeze time seen.
            freeze_ticks: self.raw_freeze_ticks,
            position: self.last_position,
            count: self.last_count.unwrap_or(0),
            quality: SampleQuality {
                age_ticks: NO_AGE,
                ..SampleQuality::default()
            },
            flags: (Flags::NO_STAMPS | Flags::NO_VELOCITY).bits(),
            // No ADC samples either: the analog position is flagged as not measured.
            analog_position: self.last_position,
            analog_rough: self.last_position,
            analog_flags: if self.analog.is_some() {
                AnalogFlags::INVALID.bits()
            } else {
                0
            },
            analog_enabled: u8::from(self.analog.is_some()),
            ..EstimateSample::default()
        }
    }

    fn publish(&mut self, cycle: u64, sample: &mut EstimateSample, device_ok: bool) {
        sample.sequence = self.sequence;
        sample.freeze_ns = self.freeze_ns;
        sample.publish_ns = self.timer.now_ns();
        if self.publisher.publish_estimate(sample).is_err() {
            self.counters.publish_errors += 1;
        }
        self.sequence += 1;
        self.last_published_cycle = Some(cycle);
        let raw = device_ok.then(|| self.raw_snapshot(cycle, sample));
        if let Some(raw) = &raw {
            if self.publisher.publish_raw(raw).is_err() {
                self.counters.publish_errors += 1;
            }
            self.raw_sequence += 1;
        }
        if self.sequence == 1 {
            send(
                &self.events,
                &mut self.counters,
                Event::FirstPublished { cycle },
            );
        }
        if self.s.record_cycles {
            let record = CycleRecord {
                sample: *sample,
                raw,
                truth: self.freeze_truth.filter(|_| device_ok),
            };
            send(&self.events, &mut self.counters, Event::Cycle(record));
        }
        self.progress.store(self.sequence, Ordering::Release);
    }

    fn raw_snapshot(&self, cycle: u64, sample: &EstimateSample) -> RawSnapshot {
        let mut channels = [RawChannel::default(); 2];
        for (k, (out, ch)) in channels.iter_mut().zip(&self.snapshot.channels).enumerate() {
            let setup = &self.s.setup[k];
            let (mode, skip_delay) = match setup.mode {
                TriggerMode::Normal => (TRIGGER_NORMAL, 0),
                TriggerMode::Skip(s) => (TRIGGER_SKIP, s.min(u32::from(u16::MAX)) as u16),
                TriggerMode::Delay(_) => (TRIGGER_DELAY, setup.delay_units),
            };
            *out = RawChannel {
                count: self.raw_counts[k],
                counter_raw: ch.counter,
                status: ch.status,
                skip_delay,
                pairs: ch.pairs.map(|p| RawStampPair {
                    count: p.count,
                    _reserved: 0,
                    stamp: p.stamp,
                }),
                trigger_mode: mode,
                new_transitions: self.raw_new[k],
                lost: u8::from(ch.status & STATUS_OVERRUN != 0),
                enabled: u8::from(ch.status & STATUS_ENABLE != 0),
                _reserved: [0; 4],
            };
        }
        RawSnapshot {
            sequence: self.raw_sequence,
            cycle,
            freeze_ticks: self.raw_freeze_ticks,
            system_time_raw: self.snapshot.system_time,
            freeze_ns: sample.freeze_ns,
            channels,
            dac_volts: sample.command_volts,
            adc_raw: [self.snapshot.adc[0], self.snapshot.adc[1], 0, 0],
            flags: sample.flags & DAEMON_FLAGS_MASK,
            _reserved: 0,
        }
    }

    /// Compute time, overruns, statistics; picks the next deadline on the original grid.
    fn account(&mut self, cycle: u64, wake: u64) {
        self.counters.cycles += 1;
        let done = self.timer.now_ns();
        let compute = done.saturating_sub(wake);
        self.compute.record(compute);
        self.compute_sum_ns += compute;
        let next_deadline = self.start_ns + (cycle + 1) * self.s.period_ns;
        let missed = if done > next_deadline {
            (done - next_deadline) / self.s.period_ns + 1
        } else {
            0
        };
        if missed > 0 {
            self.counters.overruns += missed;
            self.pending_flags |= FLAG_DEADLINE_MISSED;
            send(
                &self.events,
                &mut self.counters,
                Event::Overrun { cycle, missed },
            );
        }
        self.next_cycle = cycle + 1 + missed;
        if self
            .counters
            .cycles
            .is_multiple_of(u64::from(self.s.stats_every))
        {
            self.publish_stats();
        }
    }

    /// The statistics so far.
    pub fn stats(&self) -> Stats {
        let c = &self.counters;
        let n = c.cycles.max(1) as f64;
        let mut stats = Stats {
            sequence: self.stats_sequence,
            cycles: c.cycles,
            overruns: c.overruns,
            device_errors: c.device_errors,
            reconnects: c.reconnects,
            watchdog_trips: c.watchdog_trips,
            commands_late: c.commands_late,
            commands_same_cycle: c.commands_same_cycle,
            watchdog_cycles: c.watchdog_cycles,
            command_deadline_ns: if self.s.same_cycle {
                self.s.command_deadline_ns
            } else {
                0
            },
            time_stuck_cycles: self.time_stuck.cycles,
            time_stuck_episodes: self.time_stuck.episodes,
            nonfinite_cycles: self.not_finite.cycles,
            glitches: c.glitches,
            lost_stamp_cycles: c.lost_stamp_cycles,
            wake_latency_min_ns: self.latency.min_ns() as i64,
            wake_latency_max_ns: self.latency.max_ns() as i64,
            wake_latency_mean_ns: self.latency_sum_ns as f64 / n,
            compute_max_ns: self.compute.max_ns(),
            compute_mean_ns: self.compute_sum_ns as f64 / n,
            rate_hz: 1e9 / self.s.period_ns as f64,
            uptime_ns: self.timer.now_ns().saturating_sub(self.start_ns),
            controllers: u32::from(self.publisher.controller_attached()),
            estimate_subscribers: self.publisher.estimate_subscribers(),
            raw_subscribers: self.publisher.raw_subscribers(),
            rt_obtained: u8::from(self.rt_flags == 0),
            _reserved: [0; 3],
            wake_latency_histogram: self.wake_histogram,
            ..Stats::ZERO
        };
        if let Some(r) = &self.record {
            r.fill(&mut stats);
        }
        stats
    }

    fn publish_stats(&mut self) {
        let stats = self.stats();
        if self.publisher.publish_stats(&stats).is_err() {
            self.counters.publish_errors += 1;
        }
        self.stats_sequence += 1;
        send(
            &self.events,
            &mut self.counters,
            Event::Stats(StatsSummary::from(&stats)),
        );
    }
}

/// Sends without blocking; a full queue drops the event and counts it.
fn send(events: &Option<Sender<Event>>, counters: &mut Counters, event: Event) {
    if let Some(tx) = events {
        if tx.try_send(event).is_err() {
            counters.events_dropped += 1;
        }
    }
}
