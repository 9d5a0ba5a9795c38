//! The observers' wake-up, off the servo loop: a thread of the daemon's that signals the
//! estimate event (every client but the controller) when the loop asks it to.
//!
//! iceoryx2 0.10's notifier signals each listener with a socket send of its own (0.7 µs each
//! on the development machine), so signalling every waiting client from the loop would make
//! the loop's cycle grow with the clients. The loop signals only the controller itself and
//! hands the others to this thread with [`ObserverWaker::wake`]: one atomic add and, when the
//! thread sleeps, one futex wake (`Thread::unpark`), whatever the number of observers.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::{JoinHandle, Thread};

use iceoryx2::port::notifier::Notifier;
use shm_schema::Service;

use super::services::{self, port_error, Ipc};
use super::{IpcConfig, IpcSetupError};

/// Run first on the daemon's waker thread (`stampd-wake`), before it opens its ports: the
/// place for its scheduling policy, priority and CPU affinity. The thread inherits the
/// creating thread's (the caller of [`DaemonPorts::with_waker_setup`]) unless this changes
/// them; the daemon puts it on the loop's CPU one SCHED_FIFO priority below the loop, so it
/// runs when the loop blocks and never delays the loop's wake-up.
///
/// [`DaemonPorts::with_waker_setup`]: crate::DaemonPorts::with_waker_setup
pub type WakerSetup = Box<dyn FnOnce() + Send + 'static>;

/// What the loop and the waker thread share.
#[derive(Debug, Default)]
struct Shared {
    /// Estimates the loop asked to signal.
    requested: AtomicU64,
    /// Signals that failed (the thread goes on).
    failures: AtomicU64,
    stop: AtomicBool,
}

/// The waker thread and the loop's side of it. Dropping it stops and joins the thread.
#[derive(Debug)]
pub(crate) struct ObserverWaker {
    shared: Arc<Shared>,
    thread: Thread,
    join: Option<JoinHandle<()>>,
}

impl ObserverWaker {
    /// Starts the thread: it runs `setup` first (the daemon sets its scheduling there; this
    /// library decides nothing about real time), opens the estimate event (created by the
    /// daemon before) on a node of its own, and this returns once its notifier exists.
    pub(crate) fn spawn(
        config: &IpcConfig,
        setup: WakerSetup,
    ) -> Result<ObserverWaker, IpcSetupError> {
        let shared = Arc::new(Shared::default());
        let (ready_tx, ready_rx) = mpsc::channel();
        let config = config.clone();
        let thread_shared = Arc::clone(&shared);
        let join = std::thread::Builder::new()
            .name("stampd-wake".into())
            .spawn(move || {
                setup();
                match open_notifier(&config) {
                    Ok((node, service, notifier)) => {
                        let _ = ready_tx.send(Ok(()));
                        run(&thread_shared, &notifier);
                        drop((notifier, service, node));
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                    }
                }
            })
            .map_err(|e| IpcSetupError::Node(format!("the observer waker thread: {e}")))?;
        let thread = join.thread().clone();
        let waker = ObserverWaker { shared, thread, join: Some(join) };
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(waker),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(IpcSetupError::Node("the observer waker thread ended".into())),
        }
    }

    /// Asks the thread to signal the estimate event once more. Never blocks, allocates
    /// nothing: an atomic add, and a futex wake when the thread is asleep. Requests that
    /// come faster than the thread signals are merged (its listeners are signalled at least
    /// once after each request).
    pub(crate) fn wake(&self) {
        self.shared.requested.fetch_add(1, Ordering::Release);
        self.thread.unpark();
    }

    /// Signals that failed so far.
    pub(crate) fn failures(&self) -> u64 {
        self.shared.failures.load(Ordering::Relaxed)
    }
}

impl Drop for ObserverWaker {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        self.thread.unpark();
        if let Some(join) = self.join.take() {
            let _ = join.join();
        }
    }
}

type WakerPorts = (iceoryx2::node::Node<Ipc>, services::Event, Notifier<Ipc>);

/// The waker's node, its handle of the estimate event and its notifier.
fn open_notifier(config: &IpcConfig) -> Result<WakerPorts, IpcSetupError> {
    let which = Service::EstimateEvent;
    let node = services::create_node(config, "stampd-wake")?;
    let service = services::client_event(&node, config, which)?;
    let notifier = service
        .notifier_builder()
        .default_event_id(services::new_estimate_event())
        .create()
        .map_err(|e| port_error("notifier", config, which, e))?;
    Ok((node, service, notifier))
}

/// Sleeps until asked, signals, until stopped. A request seen once is signalled once.
fn run(shared: &Shared, notifier: &Notifier<Ipc>) {
    let mut done = 0;
    loop {
        if shared.stop.load(Ordering::Acquire) {
            return;
        }
        let requested = shared.requested.load(Ordering::Acquire);
        if requested == done {
            std::thread::park();
            continue;
        }
        done = requested;
        if notifier.notify().is_err() {
            shared.failures.fetch_add(1, Ordering::Relaxed);
        }
    }
}
