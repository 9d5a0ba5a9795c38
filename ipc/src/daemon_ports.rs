//! The daemon's side: publish estimates (to the controller and the daemon's relay), raw
//! snapshots and stats, signal the controller, take the controller's commands.

use iceoryx2::node::Node;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{PortFactory, ZeroCopySend};
use shm_schema::{Command, EstimateSample, RawSnapshot, Service, Stats, Units};

use super::cleanup::{remove_dead_nodes, DeadNodeCleanup};
use super::relay::{Relay, WakerSetup};
use super::services::{self, port_error, Event, Ipc, PubSub};
use super::{IpcConfig, IpcError, IpcSetupError};

/// The daemon's iceoryx2 node, services and ports, created once at start-up.
///
/// The hot-path calls ([`publish_estimate`](Self::publish_estimate),
/// [`publish_raw`](Self::publish_raw), [`publish_stats`](Self::publish_stats),
/// [`take_latest_command`](Self::take_latest_command)) never block and never grow anything;
/// what they allocate is stated in the [module documentation](crate).
///
/// Not `Send`: iceoryx2's single-threaded ports stay on the thread that created them, so
/// create `DaemonPorts` on the servo thread (pass it the [`IpcConfig`], which is `Send`).
#[derive(Debug)]
pub struct DaemonPorts {
    // Ports first: fields drop in order, ports before their services, services before the node.
    // The relay first of all: its last pass takes the loop's final estimate.
    /// Republishes the estimates to every client but the controller and the loggers, and
    /// signals them, from
    /// a thread of its own.
    relay: Relay,
    /// The loop's estimates: the controller and the relay subscribe.
    estimate: Publisher<Ipc, EstimateSample, ()>,
    raw: Publisher<Ipc, RawSnapshot, ()>,
    stats: Publisher<Ipc, Stats, ()>,
    /// Signals the controller's event, from the loop.
    controller_notifier: Notifier<Ipc>,
    command: Subscriber<Ipc, Command, ()>,
    units: Publisher<Ipc, Units, ()>,
    estimate_service: PubSub<EstimateSample>,
    controller_estimate_service: PubSub<EstimateSample>,
    raw_service: PubSub<RawSnapshot>,
    _stats_service: PubSub<Stats>,
    command_service: PubSub<Command>,
    _units_service: PubSub<Units>,
    event_service: Event,
    controller_event_service: Event,
    _node: Node<Ipc>,
    cleanup_at_start: DeadNodeCleanup,
    receive_errors: u64,
    signalled_inline: usize,
}

impl DaemonPorts {
    /// Removes dead nodes, then opens or creates every service under `config.prefix` and the
    /// daemon's ports. Fails with [`IpcSetupError::AlreadyRunning`] when another daemon
    /// publishes under the same prefix.
    /// The relay thread (which serves every client but the controller and the loggers) keeps the
    /// scheduling it inherits from the calling thread; see
    /// [`with_waker_setup`](Self::with_waker_setup).
    pub fn new(config: &IpcConfig) -> Result<DaemonPorts, IpcSetupError> {
        DaemonPorts::with_waker_setup(config, Box::new(|| ()))
    }

    /// [`new`](Self::new), with `waker_setup` run first on the daemon's relay thread
    /// (`stampd-relay`): the caller decides its priority and CPU (see [`WakerSetup`]).
    pub fn with_waker_setup(
        config: &IpcConfig,
        waker_setup: WakerSetup,
    ) -> Result<DaemonPorts, IpcSetupError> {
        config.validate()?;
        let cleanup_at_start = remove_dead_nodes(config)?;
        let node = services::create_node(config, "stampd")?;
        let controller_estimate_service =
            services::daemon_pubsub(&node, config, Service::ControllerEstimate)?;
        let estimate_service = services::daemon_pubsub(&node, config, Service::Estimate)?;
        let raw_service = services::daemon_pubsub(&node, config, Service::Raw)?;
        let stats_service = services::daemon_pubsub(&node, config, Service::Stats)?;
        let command_service = services::daemon_pubsub(&node, config, Service::Command)?;
        let event_service = services::daemon_event(&node, config, Service::EstimateEvent)?;
        let controller_event_service =
            services::daemon_event(&node, config, Service::ControllerEvent)?;
        let units_service = services::daemon_pubsub(&node, config, Service::Units)?;

        let estimate =
            daemon_publisher(&controller_estimate_service, config, Service::ControllerEstimate)?;
        let units = daemon_publisher(&units_service, config, Service::Units)?;
        let raw = daemon_publisher(&raw_service, config, Service::Raw)?;
        let stats = daemon_publisher(&stats_service, config, Service::Stats)?;
        let controller_notifier = controller_event_service
            .notifier_builder()
            .default_event_id(services::new_estimate_event())
            .create()
            .map_err(|e| port_error("notifier", config, Service::ControllerEvent, e))?;
        let relay = Relay::spawn(config, waker_setup)?;
        let command = command_service
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("command subscriber", config, Service::Command, e))?;
        Ok(DaemonPorts {
            relay,
            estimate,
            raw,
            stats,
            controller_notifier,
            command,
            units,
            estimate_service,
            controller_estimate_service,
            raw_service,
            _stats_service: stats_service,
            command_service,
            _units_service: units_service,
            event_service,
            controller_event_service,
            _node: node,
            cleanup_at_start,
            receive_errors: 0,
            signalled_inline: 0,
        })
    }

    /// Publishes one estimate to the controller, the loggers and the daemon's relay (the
    /// same queues however many other clients subscribe), then notifies: the controller here (one signal, when it listens), the
    /// relay with one atomic add and a futex wake; the relay republishes the estimate to
    /// every other client and signals them, so the call's cost does not grow with the
    /// clients. Between the publish and the signals the units go to clients that connected since the last estimate (one
    /// comparison when none did): a client that subscribed to the units before the
    /// estimates (as [`ClientPorts`](crate::ClientPorts) does) and received this estimate
    /// was connected to the units by then, so it has them by the time it is signalled.
    pub fn publish_estimate(&mut self, sample: &EstimateSample) -> Result<(), IpcError> {
        publish(&self.estimate, sample)?;
        self.send_units_to_new_clients()?;
        self.notify()
    }

    /// Signals the controller, then wakes the relay (every cycle: it must take every
    /// estimate, whether or not anyone listens).
    fn notify(&mut self) -> Result<(), IpcError> {
        let controller = self.controller_notifier.notify().map_err(|_| IpcError::Notify);
        self.relay.wake();
        self.signalled_inline = *controller.as_ref().unwrap_or(&0);
        controller.map(|_| ())
    }

    /// Listeners the last publish signalled itself, on the calling thread: the controller's
    /// (0 or 1); the other clients' signals go through the relay thread.
    pub fn signalled_inline(&self) -> usize {
        self.signalled_inline
    }

    /// Delivers the units (the service's history sample) to subscribers that connected
    /// since the last call.
    fn send_units_to_new_clients(&self) -> Result<(), IpcError> {
        self.units.update_connections().map_err(|_| IpcError::Send)
    }

    /// Publishes one estimate as [`publish_estimate`](Self::publish_estimate) does, but
    /// calls `finish` on the sample in shared memory right before it is sent (after the
    /// loan and the copy), and returns the sample as sent. The daemon stamps `publish_ns`
    /// there, so that the time clients measure from it is the delivery's, as iceoryx2's
    /// benchmarks measure it, not the loan's and copy's (about 2 µs at 1 kHz on the
    /// development machine, cold caches after a period's sleep).
    pub fn publish_estimate_finished(
        &mut self,
        sample: &EstimateSample,
        finish: impl FnOnce(&mut EstimateSample),
    ) -> Result<EstimateSample, IpcError> {
        let loaned = self.estimate.loan_uninit().map_err(|_| IpcError::Loan)?;
        let mut loaned = loaned.write_payload(*sample);
        finish(loaned.payload_mut());
        let sent = *loaned.payload();
        loaned.send().map_err(|_| IpcError::Send)?;
        self.send_units_to_new_clients()?;
        self.notify()?;
        Ok(sent)
    }

    /// Publishes one raw snapshot. A logger whose buffer is full does not get it (it sees
    /// the gap in `sequence`); the call never waits for it.
    pub fn publish_raw(&mut self, snapshot: &RawSnapshot) -> Result<(), IpcError> {
        publish(&self.raw, snapshot)
    }

    /// Publishes statistics.
    pub fn publish_stats(&mut self, stats: &Stats) -> Result<(), IpcError> {
        publish(&self.stats, stats)
    }

    /// Publishes the user's units; call it once at start. Clients that connect later get
    /// them as the service's history sample, delivered by
    /// [`publish_estimate`](Self::publish_estimate) and
    /// [`update_connections`](Self::update_connections).
    /// The relay's units publisher gets them too (through a channel, which may allocate: call
    /// this at start, not per cycle).
    pub fn publish_units(&mut self, units: &Units) -> Result<(), IpcError> {
        publish(&self.units, units)?;
        if self.relay.publish_units(units) {
            Ok(())
        } else {
            Err(IpcError::Send)
        }
    }

    /// The newest command received since the previous call (older ones are dropped), or
    /// `None` when none arrived. A receive failure ends the drain early; it is counted in
    /// [`receive_errors`](Self::receive_errors).
    pub fn take_latest_command(&mut self) -> Option<Command> {
        let mut newest = None;
        loop {
            match self.command.receive() {
                Ok(Some(sample)) => newest = Some(*sample.payload()),
                Ok(None) => return newest,
                Err(_) => {
                    self.receive_errors += 1;
                    return newest;
                }
            }
        }
    }

    /// Whether a controller (a command publisher) is attached. A controller that died is
    /// counted until [`remove_dead_nodes`] runs (or a new node is created).
    pub fn controller_attached(&self) -> bool {
        self.controllers() > 0
    }

    /// Connects the loop's estimate publisher to subscribers that appeared since its last
    /// send, so that a new controller gets its history sample (the newest estimate) without waiting for
    /// the next one. Sending does this too; call it while waiting without sending (the
    /// synchronous mode waits for a new controller's first answer). Cheap when nothing
    /// changed: one comparison of the subscriber list's state.
    pub fn update_connections(&self) -> Result<(), IpcError> {
        self.estimate
            .update_connections()
            .and_then(|()| self.units.update_connections())
            .map_err(|_| IpcError::Send)
    }

    /// Command publishers attached: 0 or 1.
    pub fn controllers(&self) -> usize {
        self.command_service.dynamic_config().number_of_publishers()
    }

    /// Estimate subscribers attached: the controller's and the other clients' (the relay's
    /// own is not counted).
    pub fn estimate_subscribers(&self) -> usize {
        self.estimate_service.dynamic_config().number_of_subscribers()
            + self.loop_estimate_queues().saturating_sub(1)
    }

    /// The queues each [`publish_estimate`](Self::publish_estimate) delivers to: the
    /// relay's, the controller's when one is attached (2 while one that died is not cleaned
    /// up yet) and each logger's (the clients with raw snapshots, at most `max_loggers`,
    /// which the loop serves a snapshot per cycle anyway); never more, however many other
    /// clients subscribe.
    pub fn loop_estimate_queues(&self) -> usize {
        self.controller_estimate_service.dynamic_config().number_of_subscribers()
    }

    /// Estimates the relay republished to the other clients so far.
    pub fn relayed_estimates(&self) -> u64 {
        self.relay.relayed()
    }

    /// Estimates the other clients did not get so far because the relay fell more than its
    /// queue (`estimate_buffer`) behind or failed to republish one; they see each as a gap
    /// in `sequence`. 0 while the relay keeps up.
    pub fn relay_lost(&self) -> u64 {
        self.relay.lost()
    }

    /// Clients listening to the estimate events (those that have waited on one): each is
    /// signalled every cycle, one socket send each (the controller's by the loop, the
    /// others' by the relay thread); clients that only poll are not.
    pub fn estimate_listeners(&self) -> usize {
        self.event_service.dynamic_config().number_of_listeners()
            + self.controller_event_service.dynamic_config().number_of_listeners()
    }

    /// The controller's listeners: 1 once it has waited on the event (2 while one that died
    /// is not cleaned up yet).
    pub fn controller_listeners(&self) -> usize {
        self.controller_event_service.dynamic_config().number_of_listeners()
    }

    /// Passes of the relay thread (which goes on) in which a signal to the clients other than
    /// the controller, or the units' hand-over, failed so far.
    pub fn observer_notify_failures(&self) -> u64 {
        self.relay.failures()
    }

    /// Raw subscribers (loggers) attached.
    pub fn raw_subscribers(&self) -> usize {
        self.raw_service.dynamic_config().number_of_subscribers()
    }

    /// Failed command receives so far.
    pub fn receive_errors(&self) -> u64 {
        self.receive_errors
    }

    /// What the dead-node sweep at start-up found and removed.
    pub fn cleanup_at_start(&self) -> DeadNodeCleanup {
        self.cleanup_at_start
    }
}

/// Loans an uninitialised sample, writes `value` into it and sends it: one copy, straight
/// into shared memory.
fn publish<T: Copy + core::fmt::Debug + ZeroCopySend>(
    publisher: &Publisher<Ipc, T, ()>,
    value: &T,
) -> Result<(), IpcError> {
    let sample = publisher.loan_uninit().map_err(|_| IpcError::Loan)?;
    sample.write_payload(*value).send().map_err(|_| IpcError::Send)?;
    Ok(())
}

fn daemon_publisher<T: core::fmt::Debug + ZeroCopySend + 'static>(
    service: &PubSub<T>,
    config: &IpcConfig,
    which: Service,
) -> Result<Publisher<Ipc, T, ()>, IpcSetupError> {
    services::single_publisher(service, config, which, |service| IpcSetupError::AlreadyRunning {
        service,
    })
}
