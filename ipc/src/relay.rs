//! The daemon's relay: a thread of its own that republishes every estimate of the servo
//! loop's service ([`Service::ControllerEstimate`]) on the estimate service every other client
//! subscribes to ([`Service::Estimate`]), then signals the estimate event.
//!
//! iceoryx2 0.10's publisher pushes each sample into every subscriber's queue (0.06 µs each
//! on the development machine) and its notifier signals each listener with a socket send of
//! its own (0.7 µs each), so serving every client from the loop would make the loop's cycle
//! grow with the clients. The loop serves two queues (the controller's and this relay's) and
//! hands the rest over with [`Relay::wake`]: one atomic add and, when the thread sleeps, one
//! futex wake (`Thread::unpark`), whatever the number of clients.
//!
//! The relay loses nothing while it keeps up: its queue is the service's full
//! `estimate_buffer` (4096: 4 s at 1 kHz), and it republishes each sample unchanged, so the
//! clients see the loop's `sequence`. A relay that falls further behind loses the oldest of
//! its queue; it counts them ([`Relay::lost`]), and its clients see the gap in `sequence`.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::{JoinHandle, Thread};

use iceoryx2::node::Node;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::PortFactory;
use shm_schema::{EstimateSample, Service, Units};

use super::services::{self, port_error, Event, Ipc, PubSub};
use super::{IpcConfig, IpcSetupError};

/// Run first on the daemon's relay thread (`stampd-relay`), before it opens its ports: the
/// place for its scheduling policy, priority and CPU affinity. The thread inherits the
/// creating thread's (the caller of [`DaemonPorts::with_waker_setup`]) unless this changes
/// them; the daemon puts it on the loop's CPU one SCHED_FIFO priority below the loop, so it
/// runs when the loop blocks and never delays the loop's wake-up.
///
/// [`DaemonPorts::with_waker_setup`]: crate::DaemonPorts::with_waker_setup
pub type WakerSetup = Box<dyn FnOnce() + Send + 'static>;

/// What the loop and the relay thread share.
#[derive(Debug, Default)]
struct Shared {
    /// Passes the loop asked for (one per estimate, one per units).
    requested: AtomicU64,
    /// Estimates republished.
    relayed: AtomicU64,
    /// Estimates the relay's clients did not get: gaps in `sequence` (the relay fell more
    /// than its queue behind) and failed republishes.
    lost: AtomicU64,
    /// Signals that failed (the thread goes on).
    failures: AtomicU64,
    stop: AtomicBool,
}

/// The relay thread and the loop's side of it. Dropping it stops the thread (after a last
/// pass: the loop's final estimate reaches the clients) and joins it.
#[derive(Debug)]
pub(crate) struct Relay {
    shared: Arc<Shared>,
    units: mpsc::Sender<Units>,
    thread: Thread,
    join: Option<JoinHandle<()>>,
}

impl Relay {
    /// Starts the thread: it runs `setup` first (the daemon sets its scheduling there; this
    /// library decides nothing about real time), opens its ports on the services the daemon
    /// created, on a node of its own, and this returns once they exist. Fails with
    /// [`IpcSetupError::AlreadyRunning`] when another daemon publishes the estimates.
    pub(crate) fn spawn(config: &IpcConfig, setup: WakerSetup) -> Result<Relay, IpcSetupError> {
        let shared = Arc::new(Shared::default());
        let (ready_tx, ready_rx) = mpsc::channel();
        let (units_tx, units_rx) = mpsc::channel();
        let config = config.clone();
        let thread_shared = Arc::clone(&shared);
        let join = std::thread::Builder::new()
            .name("stampd-relay".into())
            .spawn(move || {
                setup();
                match RelayPorts::open(&config) {
                    Ok(ports) => {
                        let _ = ready_tx.send(Ok(()));
                        run(&thread_shared, &ports, &units_rx);
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                    }
                }
            })
            .map_err(|e| IpcSetupError::Node(format!("the relay thread: {e}")))?;
        let thread = join.thread().clone();
        let relay = Relay { shared, units: units_tx, thread, join: Some(join) };
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(relay),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(IpcSetupError::Node("the relay thread ended".into())),
        }
    }

    /// Asks the thread for a pass: republish what the loop published since the last one,
    /// then signal. Never blocks, allocates nothing: an atomic add, and a futex wake when
    /// the thread is asleep. Requests that come faster than the thread runs are merged (a
    /// pass after each request takes everything published before it).
    pub(crate) fn wake(&self) {
        self.shared.requested.fetch_add(1, Ordering::Release);
        self.thread.unpark();
    }

    /// Hands the units to the relay's units publisher (for the clients it serves). At
    /// start, not per cycle: the channel may allocate.
    pub(crate) fn publish_units(&self, units: &Units) -> bool {
        let sent = self.units.send(*units).is_ok();
        self.wake();
        sent
    }

    /// Estimates republished so far.
    pub(crate) fn relayed(&self) -> u64 {
        self.shared.relayed.load(Ordering::Acquire)
    }

    /// Estimates the relay's clients did not get so far (see [`Shared::lost`]).
    pub(crate) fn lost(&self) -> u64 {
        self.shared.lost.load(Ordering::Acquire)
    }

    /// Signals that failed so far.
    pub(crate) fn failures(&self) -> u64 {
        self.shared.failures.load(Ordering::Relaxed)
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        self.thread.unpark();
        if let Some(join) = self.join.take() {
            let _ = join.join();
        }
    }
}

/// The relay's node, services and ports. Fields drop in order: ports before their services,
/// services before the node.
struct RelayPorts {
    input: Subscriber<Ipc, EstimateSample, ()>,
    output: Publisher<Ipc, EstimateSample, ()>,
    units: Publisher<Ipc, Units, ()>,
    notifier: Notifier<Ipc>,
    _input_service: PubSub<EstimateSample>,
    _output_service: PubSub<EstimateSample>,
    _units_service: PubSub<Units>,
    event_service: Event,
    _node: Node<Ipc>,
}

impl RelayPorts {
    fn open(config: &IpcConfig) -> Result<RelayPorts, IpcSetupError> {
        let node = services::create_node(config, "stampd-relay")?;
        let input_service = services::client_pubsub(&node, config, Service::ControllerEstimate)?;
        // Every sample: the service's full queue, nothing from before.
        let input = input_service
            .subscriber_builder()
            .buffer_size(input_service.static_config().subscriber_max_buffer_size())
            .history_request(0)
            .create()
            .map_err(|e| port_error("relay subscriber", config, Service::ControllerEstimate, e))?;
        let output_service = services::client_pubsub(&node, config, Service::Estimate)?;
        let taken = |service| IpcSetupError::AlreadyRunning { service };
        let output = services::single_publisher(&output_service, config, Service::Estimate, taken)?;
        let units_service = services::client_pubsub(&node, config, Service::Units)?;
        let units = services::single_publisher(&units_service, config, Service::Units, taken)?;
        let event_service = services::client_event(&node, config, Service::EstimateEvent)?;
        let notifier = event_service
            .notifier_builder()
            .default_event_id(services::new_estimate_event())
            .create()
            .map_err(|e| port_error("notifier", config, Service::EstimateEvent, e))?;
        Ok(RelayPorts {
            input,
            output,
            units,
            notifier,
            _input_service: input_service,
            _output_service: output_service,
            _units_service: units_service,
            event_service,
            _node: node,
        })
    }

    /// Republishes every estimate waiting in the relay's queue, in order, counting what its
    /// clients miss; `expected` is the `sequence` the next one should have.
    fn relay_pending(&self, shared: &Shared, expected: &mut u64) {
        loop {
            let sample = match self.input.receive() {
                Ok(Some(sample)) => *sample.payload(),
                Ok(None) => return,
                Err(_) => {
                    shared.lost.fetch_add(1, Ordering::Relaxed);
                    return;
                }
            };
            // Counted after the republish: a reader that sees `relayed + lost` reach a
            // sequence knows its clients have that sample (the tests wait on that sum).
            let missed = missed_before(*expected, sample.sequence);
            *expected = sample.sequence.wrapping_add(1);
            if self.republish(&sample) {
                shared.relayed.fetch_add(1, Ordering::Release);
            } else {
                shared.lost.fetch_add(1, Ordering::Release);
            }
            shared.lost.fetch_add(missed, Ordering::Release);
        }
    }

    fn republish(&self, sample: &EstimateSample) -> bool {
        match self.output.loan_uninit() {
            Ok(loaned) => loaned.write_payload(*sample).send().is_ok(),
            Err(_) => false,
        }
    }

    /// The newest units handed over since the last pass, if any, published.
    fn publish_units(&self, units: &mpsc::Receiver<Units>) -> bool {
        let Some(newest) = units.try_iter().last() else {
            return true;
        };
        match self.units.loan_uninit() {
            Ok(loaned) => loaned.write_payload(newest).send().is_ok(),
            Err(_) => false,
        }
    }

    /// One pass: the units, the estimates, the units to clients that connected meanwhile
    /// (before their signal: a client that subscribed to the units before the estimates has
    /// them with its first estimate), then one signal when anyone listens.
    fn pass(&self, shared: &Shared, units: &mpsc::Receiver<Units>, expected: &mut u64) {
        let units_ok = self.publish_units(units);
        self.relay_pending(shared, expected);
        let connected = self.units.update_connections().is_ok();
        let signalled = self.event_service.dynamic_config().number_of_listeners() == 0
            || self.notifier.notify().is_ok();
        if !(units_ok && connected && signalled) {
            shared.failures.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Estimates missing before one of `sequence`, when the one expected was `expected`.
fn missed_before(expected: u64, sequence: u64) -> u64 {
    sequence.saturating_sub(expected)
}

/// Sleeps until asked, passes, until stopped; a last pass at the stop. A request seen once
/// is served once. The daemon numbers its estimates from 0: the first one expected.
fn run(shared: &Shared, ports: &RelayPorts, units: &mpsc::Receiver<Units>) {
    let mut done = 0;
    let mut expected = 0;
    loop {
        let stop = shared.stop.load(Ordering::Acquire);
        let requested = shared.requested.load(Ordering::Acquire);
        if requested == done && !stop {
            std::thread::park();
            continue;
        }
        done = requested;
        ports.pass(shared, units, &mut expected);
        if stop {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::missed_before;

    #[test]
    fn a_gap_in_the_sequence_counts_the_estimates_missing() {
        assert_eq!(missed_before(0, 0), 0, "the first one");
        assert_eq!(missed_before(0, 4), 4, "the first ones missing");
        assert_eq!(missed_before(7, 7), 0);
        assert_eq!(missed_before(7, 10), 3);
        assert_eq!(missed_before(7, 5), 0, "an older one is no loss");
    }
}
