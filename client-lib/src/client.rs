//! [`Client`]: one connection to one running stampd.

use core::time::Duration;
use std::time::Instant;

use ipc::{remove_dead_nodes, ClientPorts, ClientRole, IpcConfig};
use shm_schema::{Command, EstimateSample, RawSnapshot, Stats, Units};

use crate::{ClientError, WaitMode};

/// How often, at most, a client that sees no estimates sweeps iceoryx2's dead nodes to find
/// out whether a silent daemon was killed.
const SWEEP_INTERVAL: Duration = Duration::from_secs(1);

/// A connection to the stampd serving one prefix and iceoryx2 root.
///
/// Per-cycle calls ([`wait`](Self::wait), [`latest`](Self::latest),
/// [`answer`](Self::answer), [`send_command`](Self::send_command), [`stats`](Self::stats),
/// [`receive_raw`](Self::receive_raw)) do not allocate, except the 48 bytes iceoryx2 0.10
/// allocates and frees inside each sent sample's loan (see the crate docs). Not `Send`:
/// iceoryx2's single-threaded ports stay on the thread that opened them.
#[derive(Debug)]
pub struct Client {
    config: IpcConfig,
    role: ClientRole,
    ports: Option<ClientPorts>,
    last: Option<EstimateSample>,
    stats: Option<Stats>,
    units: Units,
    skipped: u64,
    restarts: u64,
    /// The daemon was seen gone since the last sample: the next sample is a new run.
    gone_seen: bool,
    commands_sent: u64,
    last_sweep: Option<Instant>,
}

impl Client {
    /// Connects to the daemon under `config` (prefix and iceoryx2 root; the limits are the
    /// daemon's). `role` asks for the raw service (a logger) and the command service (a
    /// controller). Fails with [`ClientError::NoDaemon`] when none runs there, and with
    /// [`ClientError::ControllerBusy`] when another controller is attached.
    pub fn open(config: IpcConfig, role: ClientRole) -> Result<Client, ClientError> {
        let ports = open_ports(&config, role)?;
        Ok(Client {
            config,
            role,
            ports: Some(ports),
            last: None,
            stats: None,
            units: Units::default(),
            skipped: 0,
            restarts: 0,
            gone_seen: false,
            commands_sent: 0,
            last_sweep: None,
        })
    }

    /// Connects to the daemon serving `prefix` under iceoryx2's default root.
    pub fn open_prefix(prefix: &str, role: ClientRole) -> Result<Client, ClientError> {
        Client::open(IpcConfig::with_prefix(prefix), role)
    }

    /// Waits at most `timeout` for an estimate newer than the last one this client returned,
    /// and returns the newest one (older ones that arrived meanwhile are counted in
    /// [`skipped`](Self::skipped)). Fails with [`ClientError::Timeout`] when none came but
    /// the daemon is there, and [`ClientError::DaemonGone`] when it is not; a blocking wait
    /// interrupted by a signal returns [`ClientError::Ipc`] (check your stop flag, call
    /// again).
    pub fn wait(
        &mut self,
        timeout: Duration,
        mode: WaitMode,
    ) -> Result<EstimateSample, ClientError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(sample) = self.take_newest()? {
                return Ok(sample);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(self.silence_reason());
            }
            match mode {
                WaitMode::Event => {
                    self.ports_mut()?.wait_estimate_event(deadline - now)?;
                }
                WaitMode::Spin => core::hint::spin_loop(),
            }
        }
    }

    /// The newest estimate received so far (taking any pending one first), without waiting;
    /// `None` before the first.
    pub fn latest(&mut self) -> Result<Option<EstimateSample>, ClientError> {
        self.take_newest()?;
        Ok(self.last)
    }

    /// Sends a command answering the estimate of `cycle_answered` (controllers only); the
    /// daemon applies it at the start of its next cycle (same-cycle mode: in that cycle when
    /// it arrives before the command deadline, see [`answer`](Self::answer)) and reports
    /// `cycle_answered` back in
    /// [`EstimateSample::command_cycle`]. `flags`: [`COMMAND_ENABLE`](shm_schema::COMMAND_ENABLE),
    /// [`COMMAND_ZERO`](shm_schema::COMMAND_ZERO).
    pub fn send_command(
        &mut self,
        cycle_answered: u64,
        volts: f64,
        flags: u32,
    ) -> Result<(), ClientError> {
        let command =
            Command { sequence: self.commands_sent, cycle_answered, volts, flags, _reserved: 0 };
        self.ports_mut()?.send_command(&command)?;
        self.commands_sent += 1;
        Ok(())
    }

    /// Answers `estimate` with `volts` (enabled): the way to write a controller's loop,
    /// `wait` then `answer`. With the daemon's same-cycle command on, an answer sent before
    /// the estimate's [`command_deadline_ns`](EstimateSample::command_deadline_ns) is
    /// written to the DAC in the estimate's own cycle; a later one at the next cycle, and
    /// the daemon counts it late. Returns whether this answer was in time (always `true` in
    /// the next-cycle mode, where every answer is applied at the start of the next cycle).
    pub fn answer(&mut self, estimate: &EstimateSample, volts: f64) -> Result<bool, ClientError> {
        self.send_command(estimate.cycle, volts, shm_schema::COMMAND_ENABLE)?;
        Ok(in_time(estimate, monotonic_ns()))
    }

    /// The newest statistics the daemon published (it publishes every N cycles), `None`
    /// before the first.
    pub fn stats(&mut self) -> Result<Option<Stats>, ClientError> {
        if let Some(stats) = self.ports_mut()?.latest_stats()? {
            self.stats = Some(stats);
        }
        Ok(self.stats)
    }

    /// The daemon's units (its `[units]` configuration): they arrive with the first estimate
    /// (before it, and from a daemon without units, plain counts). Convert with
    /// [`Units::position`], [`Units::counts`] and [`Units::rate`]; estimates and commands
    /// stay in counts.
    pub fn units(&mut self) -> Result<Units, ClientError> {
        if let Some(units) = self.ports_mut()?.latest_units()? {
            self.units = units;
        }
        Ok(self.units)
    }

    /// The oldest raw snapshot not received yet (loggers: open with [`ClientRole::raw`]),
    /// or `None`. The raw service never drops a snapshot silently: a logger that fell
    /// behind sees a gap in [`RawSnapshot::sequence`].
    pub fn receive_raw(&mut self) -> Result<Option<RawSnapshot>, ClientError> {
        Ok(self.ports_mut()?.receive_raw()?)
    }

    /// The oldest estimate not received yet, in order, or `None` (for clients that want
    /// every sample, like loggers; controllers use [`wait`](Self::wait): a controller's
    /// queue holds only the newest [`ipc::CONTROLLER_ESTIMATE_BUFFER`], older ones are
    /// counted in [`skipped`](Self::skipped)).
    pub fn receive_estimate(&mut self) -> Result<Option<EstimateSample>, ClientError> {
        let sample = self.ports_mut()?.receive_estimate()?;
        if let Some(s) = sample {
            self.note(s);
        }
        Ok(sample)
    }

    /// Blocks until the daemon signals a new estimate or `timeout` passes; `true` when it
    /// signalled.
    pub fn wait_event(&mut self, timeout: Duration) -> Result<bool, ClientError> {
        Ok(self.ports_mut()?.wait_estimate_event(timeout)?)
    }

    /// Whether a daemon publishes on this client's services right now. A daemon killed with
    /// `kill -9` counts until iceoryx2's dead-node sweep removes it, which
    /// [`wait`](Self::wait) runs (at most once a second) when estimates stop coming.
    pub fn daemon_present(&self) -> bool {
        self.ports.as_ref().is_some_and(ClientPorts::daemon_present)
    }

    /// Sweeps iceoryx2's dead nodes now (allocates; not for the servo path), then tells
    /// whether a daemon is present.
    pub fn check_daemon(&mut self) -> bool {
        // A failed sweep leaves the answer as it was; the next one retries.
        let _ = remove_dead_nodes(&self.config);
        self.last_sweep = Some(Instant::now());
        self.daemon_present()
    }

    /// Drops the connection and opens it again (after [`ClientError::DaemonGone`], once a
    /// daemon runs again). The controller role is released first, so this client can take
    /// it back. On failure the client stays disconnected; call again later.
    pub fn reconnect(&mut self) -> Result<(), ClientError> {
        self.ports = None;
        let _ = remove_dead_nodes(&self.config);
        self.ports = Some(open_ports(&self.config, self.role)?);
        self.last_sweep = None;
        Ok(())
    }

    /// Estimates this client did not return from [`wait`](Self::wait): overtaken by newer
    /// ones before it looked, or lost (a gap in the sequence).
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// How often the daemon restarted under this client: samples came again after it was
    /// seen gone, or its sample sequence started over.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Commands sent so far.
    pub fn commands_sent(&self) -> u64 {
        self.commands_sent
    }

    /// The prefix, root and limits this client connects with.
    pub fn config(&self) -> &IpcConfig {
        &self.config
    }

    /// Whether this client holds the command service.
    pub fn is_controller(&self) -> bool {
        self.ports.as_ref().is_some_and(ClientPorts::is_controller)
    }

    fn ports_mut(&mut self) -> Result<&mut ClientPorts, ClientError> {
        self.ports.as_mut().ok_or(ClientError::DaemonGone)
    }

    /// Receives everything pending and keeps the newest.
    fn take_newest(&mut self) -> Result<Option<EstimateSample>, ClientError> {
        let ports = self.ports_mut()?;
        let mut newest = None;
        while let Some(sample) = ports.receive_estimate()? {
            newest = Some(sample);
        }
        if let Some(sample) = newest {
            self.note(sample);
        }
        Ok(newest)
    }

    /// Books a received sample: restart and gap detection by sequence.
    fn note(&mut self, sample: EstimateSample) {
        if let Some(prev) = self.last {
            if self.gone_seen || sample.sequence <= prev.sequence {
                self.restarts += 1;
            } else {
                // Samples between the previous one and this one, not returned here.
                self.skipped += sample.sequence - prev.sequence - 1;
            }
        }
        self.gone_seen = false;
        self.last = Some(sample);
    }

    /// Why nothing came: the daemon is gone, or it is only slow.
    fn silence_reason(&mut self) -> ClientError {
        let due = self.last_sweep.is_none_or(|t| t.elapsed() >= SWEEP_INTERVAL);
        let present = if due { self.check_daemon() } else { self.daemon_present() };
        if present {
            ClientError::Timeout
        } else {
            self.gone_seen = true;
            ClientError::DaemonGone
        }
    }
}

/// Whether an answer sent at host monotonic `now_ns` makes `estimate`'s command deadline.
pub(crate) fn in_time(estimate: &EstimateSample, now_ns: u64) -> bool {
    estimate.command_deadline_ns == 0 || now_ns < estimate.command_deadline_ns
}

/// `CLOCK_MONOTONIC` now, ns: the daemon's time base.
fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Opens the ports; services that outlived their daemon (held open by other clients) count
/// as no daemon.
fn open_ports(config: &IpcConfig, role: ClientRole) -> Result<ClientPorts, ClientError> {
    let no_daemon = || ClientError::NoDaemon { prefix: config.prefix.clone() };
    let ports =
        ClientPorts::open(config, role).map_err(|e| ClientError::from_setup(e, &config.prefix))?;
    if ports.daemon_present() {
        return Ok(ports);
    }
    remove_dead_nodes(config).map_err(|_| no_daemon())?;
    if ports.daemon_present() {
        Ok(ports)
    } else {
        Err(no_daemon())
    }
}
