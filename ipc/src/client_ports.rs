//! The client's side: what a controller, a logger or a monitor opens. `client-lib` builds on
//! it; it depends only on `shm-schema`, iceoryx2 and the rest of this module, so it can move
//! into its own crate unchanged.

use core::time::Duration;

use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{PortFactory, ZeroCopySend};
use shm_schema::{Command, EstimateSample, RawSnapshot, Service, Stats, Units};

use super::services::{self, port_error, Event, Ipc, PubSub};
use super::{IpcConfig, IpcError, IpcSetupError};

/// Which optional ports a client wants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClientRole {
    /// Subscribe to the raw snapshots (a logger). Each raw subscriber holds
    /// `raw_buffer` samples of the daemon's shared memory.
    pub raw: bool,
    /// Take the command service (a controller). Only one client at a time may.
    pub controller: bool,
}

/// A client's iceoryx2 node and ports on one daemon's services. Not `Send`: keep it on the
/// thread that opened it.
#[derive(Debug)]
pub struct ClientPorts {
    estimate: Subscriber<Ipc, EstimateSample, ()>,
    raw: Option<Subscriber<Ipc, RawSnapshot, ()>>,
    stats: Subscriber<Ipc, Stats, ()>,
    /// Created at the first wait on the event: the daemon signals each listener every
    /// cycle (one socket send each), so a client that only polls (spinning controllers,
    /// monitors) must not hold one. The controller's listens to its own event, which the
    /// servo loop signals itself; the others' to the estimate event.
    listener: Option<Listener<Ipc>>,
    command: Option<Publisher<Ipc, Command, ()>>,
    units: Option<Subscriber<Ipc, Units, ()>>,
    estimate_service: PubSub<EstimateSample>,
    _raw_service: Option<PubSub<RawSnapshot>>,
    _stats_service: PubSub<Stats>,
    _command_service: Option<PubSub<Command>>,
    _units_service: Option<PubSub<Units>>,
    event_service: Event,
    _node: Node<Ipc>,
}

impl ClientPorts {
    /// Opens the services of the daemon under `config.prefix`. Fails with
    /// [`IpcSetupError::NoDaemon`] when there is none, and, for a controller, with
    /// [`IpcSetupError::ControllerBusy`] when another controller is attached.
    pub fn open(config: &IpcConfig, role: ClientRole) -> Result<ClientPorts, IpcSetupError> {
        let node = services::create_node(config, "stampd-client")?;
        // The command publisher before any estimate subscription: every estimate this
        // controller receives live was published, and so answered by the daemon's safety
        // rule, after the daemon could see the controller attached. The other order left
        // a window (the subscriber up, the publisher not yet) in which the daemon published
        // an estimate, decided its command with no controller (0 V, NO_CONTROLLER) and the
        // new controller then answered that estimate in vain: the lockstep test
        // `a_new_controller_gets_its_first_estimate_at_once_in_lockstep_mode` failed so,
        // 4 runs in 30 under load. A second controller is refused here, before it
        // subscribes to anything.
        let (command_service, command) = if role.controller {
            let service = services::client_pubsub(&node, config, Service::Command)?;
            let publisher = services::single_publisher(&service, config, Service::Command, |s| {
                IpcSetupError::ControllerBusy { service: s }
            })?;
            (Some(service), Some(publisher))
        } else {
            (None, None)
        };
        let estimate_service = estimate_service(&node, config, role)?;
        // The units before the estimates: the daemon hands the units to new subscribers
        // right after each estimate's send and before its signal, so a client subscribed to
        // the units before the estimates has them with its first estimate (issue 14: the
        // other order gave the C and Rust clients counts one time in three). A daemon from
        // before the units service has none: its clients see counts.
        let (units_service, units) =
            match services::client_pubsub::<Units>(&node, config, Service::Units) {
                Ok(service) => {
                    let subscriber = subscriber(&service, config, Service::Units, 1)?;
                    (Some(service), Some(subscriber))
                }
                Err(IpcSetupError::NoDaemon { .. }) => (None, None),
                Err(e) => return Err(e),
            };
        // Estimates before raw snapshots: every raw snapshot a logger receives was published
        // after its estimate subscription, so its estimate comes too (the same cycle's, when
        // published just before, as the history sample): a recording has estimates from its
        // first row.
        let estimate = if role.controller {
            // A controller answers the newest estimate only: a short queue (the oldest
            // dropped when full, as a gap in `sequence`) instead of the service's 4096,
            // which a logger needs to lag without loss. The publisher's push into a short
            // queue touches the same few lines every cycle: the spinning publish -> receive
            // p50 0.07-0.41 us shorter in iceoryx2_floor (README, "Latency and the control
            // path").
            estimate_subscriber(&estimate_service, config, CONTROLLER_ESTIMATE_BUFFER)?
        } else {
            subscriber(&estimate_service, config, Service::Estimate, 1)?
        };
        let stats_service = services::client_pubsub(&node, config, Service::Stats)?;
        let event_service = client_event(&node, config, role)?;
        let (raw_service, raw) = if role.raw {
            let service = services::client_pubsub(&node, config, Service::Raw)?;
            let subscriber = subscriber(&service, config, Service::Raw, 0)?;
            (Some(service), Some(subscriber))
        } else {
            (None, None)
        };
        Ok(ClientPorts {
            estimate,
            raw,
            stats: subscriber(&stats_service, config, Service::Stats, 1)?,
            listener: None,
            command,
            units,
            _units_service: units_service,
            estimate_service,
            _raw_service: raw_service,
            _stats_service: stats_service,
            _command_service: command_service,
            event_service,
            _node: node,
        })
    }

    /// The oldest estimate not received yet, or `None`.
    pub fn receive_estimate(&mut self) -> Result<Option<EstimateSample>, IpcError> {
        receive(&self.estimate)
    }

    /// The newest estimate not received yet, dropping older ones, or `None`.
    pub fn latest_estimate(&mut self) -> Result<Option<EstimateSample>, IpcError> {
        newest(&self.estimate)
    }

    /// The oldest raw snapshot not received yet, or `None` (always `None` without the
    /// [`ClientRole::raw`] role).
    pub fn receive_raw(&mut self) -> Result<Option<RawSnapshot>, IpcError> {
        match &self.raw {
            Some(raw) => receive(raw),
            None => Ok(None),
        }
    }

    /// The newest statistics not received yet, or `None`.
    pub fn latest_stats(&mut self) -> Result<Option<Stats>, IpcError> {
        newest(&self.stats)
    }

    /// The daemon's units, when they arrived since the last call (once, soon after
    /// opening), or `None`.
    pub fn latest_units(&mut self) -> Result<Option<Units>, IpcError> {
        match &self.units {
            Some(units) => newest(units),
            None => Ok(None),
        }
    }

    /// Blocks until the daemon signals a new estimate or `timeout` passes; `true` when it
    /// signalled (then [`receive_estimate`](Self::receive_estimate) has something). Signals
    /// that arrived before the call count, once this client has waited on the event: the
    /// first call connects to the event (a client that only polls never does, and costs
    /// the daemon no signal per cycle), and returns `true` at once when an estimate is
    /// already pending, so none published while connecting is waited past.
    pub fn wait_estimate_event(&mut self, timeout: Duration) -> Result<bool, IpcError> {
        if self.connect_listener()? {
            return Ok(true);
        }
        let Some(listener) = &self.listener else {
            return Err(IpcError::Wait);
        };
        let n = listener.timed_wait(|_| (), timeout).map_err(|_| IpcError::Wait)?;
        Ok(n > 0)
    }

    /// Consumes the estimate signals already pending, without blocking; `true` when any was
    /// (the first call connects to the event, as [`wait_estimate_event`](Self::wait_estimate_event)
    /// does).
    pub fn try_estimate_event(&mut self) -> Result<bool, IpcError> {
        if self.connect_listener()? {
            return Ok(true);
        }
        let Some(listener) = &self.listener else {
            return Err(IpcError::Wait);
        };
        let n = listener.try_wait(|_| ()).map_err(|_| IpcError::Wait)?;
        Ok(n > 0)
    }

    /// Creates the event listener unless it exists; `true` when it was just created and an
    /// estimate is already pending (its signal may have gone before the listener existed).
    fn connect_listener(&mut self) -> Result<bool, IpcError> {
        if self.listener.is_some() {
            return Ok(false);
        }
        let listener =
            self.event_service.listener_builder().create().map_err(|_| IpcError::Wait)?;
        self.listener = Some(listener);
        self.estimate.has_samples().map_err(|_| IpcError::Receive)
    }

    /// Whether this client listens to the estimate event (it has waited on it).
    pub fn listens(&self) -> bool {
        self.listener.is_some()
    }

    /// Sends a command (controllers only: [`IpcError::NotController`] without the role).
    pub fn send_command(&mut self, command: &Command) -> Result<(), IpcError> {
        let publisher = self.command.as_ref().ok_or(IpcError::NotController)?;
        let sample = publisher.loan_uninit().map_err(|_| IpcError::Loan)?;
        sample.write_payload(*command).send().map_err(|_| IpcError::Send)?;
        Ok(())
    }

    /// Whether this client holds the command service.
    pub fn is_controller(&self) -> bool {
        self.command.is_some()
    }

    /// Whether a daemon publishes estimates right now (its publisher is registered). A
    /// daemon killed with `kill -9` counts until a dead-node sweep removes it.
    pub fn daemon_present(&self) -> bool {
        self.estimate_service.dynamic_config().number_of_publishers() > 0
    }
}

/// The estimates a client of `role` subscribes to: the servo loop's own for the controller and
/// for a logger (it pairs each raw snapshot, which the loop publishes itself, with its
/// estimate: through the relay the estimate could come after its snapshot), the relay's for
/// the others. A daemon from before the relay publishes the estimate service only: its
/// clients all subscribe there.
fn estimate_service(
    node: &Node<Ipc>,
    config: &IpcConfig,
    role: ClientRole,
) -> Result<PubSub<EstimateSample>, IpcSetupError> {
    if role.controller || role.raw {
        match services::client_pubsub(node, config, Service::ControllerEstimate) {
            Err(IpcSetupError::NoDaemon { .. }) => {}
            other => return other,
        }
    }
    services::client_pubsub(node, config, Service::Estimate)
}

/// The event a client of `role` waits on: the controller's own, signalled by the servo loop
/// itself, or the estimate event, signalled by the daemon's waker thread. A daemon from
/// before the controller's event signals the estimate event only: its controller waits there.
fn client_event(
    node: &Node<Ipc>,
    config: &IpcConfig,
    role: ClientRole,
) -> Result<Event, IpcSetupError> {
    if role.controller {
        match services::client_event(node, config, Service::ControllerEvent) {
            Err(IpcSetupError::NoDaemon { .. }) => {}
            other => return other,
        }
    }
    services::client_event(node, config, Service::EstimateEvent)
}

/// The newest sample not received yet on `subscriber`, dropping older ones, or `None`.
fn newest<T: Copy + core::fmt::Debug + ZeroCopySend>(
    subscriber: &Subscriber<Ipc, T, ()>,
) -> Result<Option<T>, IpcError> {
    let mut newest = None;
    while let Some(sample) = receive(subscriber)? {
        newest = Some(sample);
    }
    Ok(newest)
}

fn receive<T: Copy + core::fmt::Debug + ZeroCopySend>(
    subscriber: &Subscriber<Ipc, T, ()>,
) -> Result<Option<T>, IpcError> {
    match subscriber.receive() {
        Ok(Some(sample)) => Ok(Some(*sample.payload())),
        Ok(None) => Ok(None),
        Err(_) => Err(IpcError::Receive),
    }
}

/// Estimates a controller's subscriber holds (the newest first; the service allows up to
/// [`IpcLimits::estimate_buffer`](crate::IpcLimits::estimate_buffer)).
pub const CONTROLLER_ESTIMATE_BUFFER: usize = 2;

/// The estimate subscriber with a queue of `buffer` samples (at most the service's) and
/// the history sample.
fn estimate_subscriber(
    service: &PubSub<EstimateSample>,
    config: &IpcConfig,
    buffer: usize,
) -> Result<Subscriber<Ipc, EstimateSample, ()>, IpcSetupError> {
    // A daemon configured with a shorter queue than `buffer` would refuse it.
    let buffer = buffer.min(service.static_config().subscriber_max_buffer_size());
    service
        .subscriber_builder()
        .buffer_size(buffer)
        .history_request(1.min(buffer))
        .create()
        .map_err(|e| port_error("subscriber", config, Service::Estimate, e))
}

/// A subscriber with the service's full buffer, asking for `history` past samples.
fn subscriber<T: Copy + core::fmt::Debug + ZeroCopySend>(
    service: &PubSub<T>,
    config: &IpcConfig,
    which: Service,
    history: usize,
) -> Result<Subscriber<Ipc, T, ()>, IpcSetupError> {
    service
        .subscriber_builder()
        .history_request(history)
        .create()
        .map_err(|e| port_error("subscriber", config, which, e))
}
