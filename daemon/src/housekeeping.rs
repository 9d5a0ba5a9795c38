//! The housekeeping thread: everything the loop must not do itself. It drains the loop's
//! bounded event queue, logs, pings systemd and writes files.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;

use crate::events::Event;
use crate::events::StatsSummary;
use crate::record::Recorder;
use crate::sd_notify::Notifier;

/// What the housekeeping thread is given.
#[derive(Debug)]
pub struct HousekeepingSetup {
    /// The service manager connection.
    pub notifier: Notifier,
    /// systemd's watchdog interval; pings go out at half of it while the loop advances.
    pub watchdog: Option<Duration>,
    /// File output.
    pub recorder: Option<Recorder>,
    /// Poll period of the queue.
    pub poll: Duration,
    /// The daemon's services: dead clients' resources are swept every second, off the loop,
    /// so a controller killed with `kill -9` frees the command service.
    pub ipc: Option<ipc::IpcConfig>,
}

/// What the housekeeping thread saw, returned when it ends.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HousekeepingSummary {
    /// The newest statistics.
    pub last_stats: Option<StatsSummary>,
    /// Events handled.
    pub events: u64,
    /// Watchdog pings sent.
    pub watchdog_pings: u64,
    /// Whether READY=1 was sent.
    pub ready_sent: bool,
    /// Recording rows refused by the writer.
    pub rows_refused: u64,
}

/// A running housekeeping thread.
#[derive(Debug)]
pub struct Housekeeping {
    handle: JoinHandle<HousekeepingSummary>,
    done: Arc<AtomicBool>,
}

impl Housekeeping {
    /// Starts the thread on `events`; `progress` is the loop's published-sample counter.
    pub fn spawn(
        setup: HousekeepingSetup,
        events: Receiver<Event>,
        progress: Arc<AtomicU64>,
    ) -> std::io::Result<Housekeeping> {
        let done = Arc::new(AtomicBool::new(false));
        let done2 = Arc::clone(&done);
        let handle = std::thread::Builder::new()
            .name("stampd-housekeeping".into())
            .spawn(move || run(setup, &events, &progress, &done2))?;
        Ok(Housekeeping { handle, done })
    }

    /// Tells the thread the loop has ended; it drains the queue, sends STOPPING=1, closes
    /// files and returns its summary.
    pub fn finish(self) -> HousekeepingSummary {
        self.done.store(true, Ordering::Release);
        self.handle.join().unwrap_or_default()
    }
}

struct State {
    setup: HousekeepingSetup,
    summary: HousekeepingSummary,
}

fn run(
    setup: HousekeepingSetup,
    events: &Receiver<Event>,
    progress: &AtomicU64,
    done: &AtomicBool,
) -> HousekeepingSummary {
    let ping_every = setup.watchdog.map(|w| w / 2);
    let poll = setup.poll;
    let mut st = State { setup, summary: HousekeepingSummary::default() };
    let mut last_progress = 0;
    let mut last_ping = Instant::now();
    let mut last_sweep = Instant::now();
    loop {
        // Polling, not blocking: a blocked receiver would make the loop's sends wake it
        // through a lock.
        let finished = done.load(Ordering::Acquire);
        while let Ok(event) = events.try_recv() {
            st.handle(event);
        }
        if let Some(every) = ping_every {
            let now = progress.load(Ordering::Acquire);
            if now != last_progress && last_ping.elapsed() >= every {
                last_progress = now;
                last_ping = Instant::now();
                if st.setup.notifier.watchdog().is_ok() {
                    st.summary.watchdog_pings += 1;
                }
            }
        }
        if last_sweep.elapsed() >= Duration::from_secs(1) {
            last_sweep = Instant::now();
            st.sweep_dead_nodes();
        }
        if finished {
            break;
        }
        std::thread::sleep(poll);
    }
    if let Err(e) = st.setup.notifier.stopping() {
        tracing::warn!("sd_notify STOPPING=1: {e}");
    }
    if let Some(rec) = st.setup.recorder.take() {
        st.summary.rows_refused = rec.rows_refused();
        match rec.finish() {
            Ok(counts) => tracing::info!("recording: {}", counts.summary()),
            Err(e) => tracing::error!("recording: {e}"),
        }
    }
    st.summary
}

impl State {
    fn sweep_dead_nodes(&mut self) {
        let Some(ipc) = &self.setup.ipc else {
            return;
        };
        match ipc::remove_dead_nodes(ipc) {
            Ok(r) if r.removed > 0 => tracing::info!("removed {} dead client node(s)", r.removed),
            Ok(_) => {}
            Err(e) => tracing::warn!("dead-node sweep: {e}"),
        }
    }

    fn handle(&mut self, event: Event) {
        self.summary.events += 1;
        match event {
            Event::FirstPublished { cycle } => {
                tracing::info!("first sample published (cycle {cycle})");
                match self.setup.notifier.ready("publishing") {
                    Ok(()) => self.summary.ready_sent = true,
                    Err(e) => tracing::warn!("sd_notify READY=1: {e}"),
                }
            }
            Event::Stats(s) => {
                self.summary.last_stats = Some(s);
                tracing::debug!(
                    "cycles {} overruns {} device errors {} wake-up latency mean {:.1} µs max {:.1} µs",
                    s.cycles,
                    s.overruns,
                    s.device_errors,
                    s.wake_latency_mean_ns / 1000.0,
                    s.wake_latency_max_ns as f64 / 1000.0
                );
            }
            Event::DeviceError { cycle, error } => {
                tracing::warn!("cycle {cycle}: device error: {error}; DAC to 0 V, reconnecting")
            }
            Event::ReconnectFailed {
                cycle,
                backoff_cycles,
            } => tracing::warn!(
                "cycle {cycle}: reconnect failed; next attempt in {backoff_cycles} cycles"
            ),
            Event::Reconnected { cycle } => tracing::info!("cycle {cycle}: device reconnected"),
            Event::WatchdogTripped { cycle } => tracing::warn!(
                "cycle {cycle}: command watchdog tripped: no fresh command, DAC at 0 V"
            ),
            Event::WatchdogCleared { cycle } => {
                tracing::info!("cycle {cycle}: commands again, watchdog cleared")
            }
            Event::Overrun { cycle, missed } => {
                tracing::debug!("cycle {cycle}: overrun, {missed} deadline(s) missed")
            }
            Event::Glitch { cycle } => {
                tracing::warn!("cycle {cycle}: count glitch (logged once per episode)")
            }
            Event::GlitchEnded { cycle, cycles } => {
                tracing::info!("cycle {cycle}: the count glitch episode ended after {cycles} cycles")
            }
            Event::TimeStuck { cycle } => tracing::warn!(
                "cycle {cycle}: the device's system-time register is stuck (the freeze time does not advance); publishing the plain count, flagged TIME_STUCK"
            ),
            Event::TimeStuckEnded { cycle, cycles } => tracing::warn!(
                "cycle {cycle}: the system-time register advances again after {cycles} stuck cycles"
            ),
            Event::NotFinite { cycle } => tracing::warn!(
                "cycle {cycle}: the estimate was not finite; publishing the plain count, flagged NOT_FINITE (logged once per episode)"
            ),
            Event::Cycle(record) => {
                if let Some(rec) = self.setup.recorder.as_mut() {
                    if let Err(e) = rec.write(&record) {
                        tracing::error!("recording: {e}; recording stopped");
                        rec.status().stopped();
                        self.setup.recorder = None;
                    }
                }
            }
        }
    }
}
