//! # ipc: stampd's iceoryx2 layer
//!
//! The services of `shm-schema`, created and served by the daemon ([`DaemonPorts`]) and
//! opened by clients ([`ClientPorts`]). Both sides need the same service names, settings and
//! iceoryx2 configuration, so they live here, in one small crate that depends only on
//! `shm-schema` and iceoryx2: the daemon builds its loop on [`DaemonPorts`], `client-lib`
//! builds its client API on [`ClientPorts`], and neither depends on the other.
//!
//! ## Example
//! A daemon's ports and a client's, in one process for the example:
//! ```
//! use std::time::Duration;
//!
//! use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig};
//! use shm_schema::{Command, EstimateSample, COMMAND_ENABLE};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let root = tempfile::tempdir()?; // isolation: a private iceoryx2 root and prefix
//! let mut config = IpcConfig::with_prefix(&format!("stampd-doc/{}", std::process::id()));
//! config.root = Some(root.path().to_path_buf());
//!
//! let mut daemon = DaemonPorts::new(&config)?;
//! let role = ClientRole { raw: false, controller: true };
//! let mut controller = ClientPorts::open(&config, role)?;
//!
//! let sample = EstimateSample { cycle: 7, position: 1.5, ..EstimateSample::default() };
//! daemon.publish_estimate(&sample)?;
//! assert!(controller.wait_estimate_event(Duration::from_secs(5))?);
//! let estimate = controller.receive_estimate()?.ok_or("no estimate")?;
//! assert_eq!(estimate.position, 1.5);
//!
//! let command = Command {
//!     cycle_answered: estimate.cycle,
//!     volts: 0.25,
//!     flags: COMMAND_ENABLE,
//!     ..Command::default()
//! };
//! controller.send_command(&command)?;
//! assert_eq!(daemon.take_latest_command(), Some(command));
//! # Ok(())
//! # }
//! ```
//!
//! ## Services and their settings
//! | service | daemon | clients | buffer per subscriber | when a subscriber lags |
//! |---|---|---|---|---|
//! | `ctl-estimate` | the only publisher (the servo loop) | the controller, the loggers (clients with raw snapshots: each pairs a snapshot with its estimate, which must not come later), the daemon's relay, and a spare | the controller's [`CONTROLLER_ESTIMATE_BUFFER`] (2: it answers the newest), the relay's `estimate_buffer`, history 1 | its oldest sample is dropped (safe overflow); the relay counts it |
//! | `estimate` | the only publisher (the daemon's relay thread, every estimate of `ctl-estimate` unchanged) | up to `max_clients`: every client but the controller and the loggers | `estimate_buffer` (4096, as deep as `raw_buffer` so a lagging logger keeps every estimate), history 1 | its oldest sample is dropped (safe overflow) |
//! | `raw` | the only publisher | up to `max_loggers` | `raw_buffer` (4096), no history | the new sample is discarded for it |
//! | `stats` | the only publisher | up to `max_clients` | 4, history 1 | its oldest is dropped |
//! | `command` | the only subscriber | one publisher | `command_buffer` (8) | its oldest is dropped |
//! | `estimate-event` | the only notifier (its relay thread) | up to `max_clients` listeners: every client but the controller, each created at its client's first wait on the event (clients that only poll cost no signal per cycle) | — | — |
//! | `ctl-event` | the only notifier (the servo loop) | the controller's listener (created at its first wait), and one spare | — | — |
//!
//! ## The relay, and what the clients cost the loop
//! iceoryx2 0.10's publisher pushes each sample into every subscriber's queue, and its
//! notifier signals each listener with a socket send of its own, so a loop that served every
//! client would take longer with each. The loop publishes to `ctl-estimate`, which only the
//! controller, the loggers (at most `max_loggers`, 4: the loop serves each a raw snapshot
//! per cycle anyway, and a logger pairs the snapshot with its estimate, which through the
//! relay could arrive after it) and the daemon's relay subscribe to, signals only the
//! controller ([`DaemonPorts::publish_estimate`]: 2 + loggers queues and one send), and wakes
//! the relay, a
//! thread of the daemon's (`stampd-relay`; the daemon puts it on the loop's CPU one
//! SCHED_FIFO priority below it through [`WakerSetup`], this crate sets no scheduling
//! itself): an atomic add and one futex wake, the same for 0 or 16 other clients
//! (monitors, scopes, `stampctl status`, the Python subscriber). The relay
//! runs once the loop blocks (after its cycle, or while it waits for the controller's
//! answer): it republishes every estimate it has not yet passed on, in order and unchanged
//! (its `sequence` too), on `estimate`, then signals `estimate-event` when anyone listens:
//! every other client is one thread hop behind the controller. Its queue is
//! `estimate_buffer` deep (4 s at 1 kHz); a relay that falls further behind loses the
//! oldest, counts them ([`DaemonPorts::relay_lost`]), and its clients see the gap in
//! `sequence`, as for their own queue.
//!
//! The daemon's publishers never block: safe overflow replaces the oldest sample, and the
//! raw service's `DiscardData` back-pressure drops the new sample for a full subscriber
//! without retrying. The raw service is lossless for a logger that drains its buffer
//! faster than the daemon fills it (it may stall for `raw_buffer / rate`: 4 s at 1 kHz,
//! 0.4 s at 10 kHz); a logger that falls further behind keeps the contiguous run it has and
//! sees the gap in [`RawSnapshot::sequence`](shm_schema::RawSnapshot::sequence), never a
//! silent drop. Every service allows one publisher, so a second daemon on the same prefix
//! fails with [`IpcSetupError::AlreadyRunning`] and a second controller with
//! [`IpcSetupError::ControllerBusy`].
//!
//! ## Configuration and isolation
//! [`IpcConfig`] (prefix, iceoryx2 root path, [`IpcLimits`]) builds the iceoryx2 `Config` in
//! code: no config file is searched, so iceoryx2's "No config file was loaded" warning never
//! appears. Tests use a unique prefix and a temporary root each. iceoryx2's own signal
//! handling is disabled: the daemon handles SIGINT and SIGTERM.
//!
//! ## Crashed processes
//! [`remove_dead_nodes`] lists the iceoryx2 nodes and removes the stale resources of dead
//! ones (ports, service registrations, shared memory). [`DaemonPorts::new`] runs it before
//! creating anything; the daemon's housekeeping thread should run it periodically, off the
//! servo loop, so that a controller killed with `kill -9` frees the command service for the
//! next one (a new client's node creation also sweeps dead nodes).
//!
//! ## Permissions
//! iceoryx2 resources are owner-only (see `shm_schema`'s front page): the daemon and its
//! clients run as one service user. A client of another user fails to open the services.
//!
//! ## Allocation per cycle
//! Measured with a counting global allocator (test `ipc_allocation`), in steady state:
//!
//! | call | allocations | bytes | freed |
//! |---|---|---|---|
//! | [`DaemonPorts::publish_estimate`] (loan, write, send, notify, wake the relay) | 1 | 48 | yes, at send |
//! | [`DaemonPorts::publish_raw`] | 1 | 48 | yes |
//! | [`DaemonPorts::publish_stats`] (every N cycles) | 1 | 48 | yes |
//! | [`DaemonPorts::take_latest_command`], connection counts | 0 | 0 | — |
//! | [`ClientPorts`] receive, event wait | 0 | 0 | — |
//! | [`ClientPorts::send_command`] | 1 | 48 | yes |
//!
//! So the daemon's cycle makes **2 allocations of 48 bytes** (estimate and raw), plus one
//! more on the cycles that publish stats, each freed before the call returns. They are all
//! inside iceoryx2 0.10's loan (the relay's republish allocates the same, on its own thread): every loaned sample gets an `Rc` of its shared state
//! (`ChunkMutSharedState`, the `SingleThreaded` policy of `ipc::Service`). There is no
//! non-allocating send path: `send_copy` and `loan` go through the same loan (checked by
//! the same test), and the thread-safe service flavour allocates an `Arc` plus a mutex
//! instead. The notifier, the receive side and the command drain allocate nothing. What
//! remains is a same-size malloc/free pair, which glibc serves from the thread's tcache
//! (no lock, no system call; the block is reused every cycle). The test fails if any call
//! allocates more than stated.
//!
//! ## Threads
//! iceoryx2's single-threaded ports are not `Send`: create [`DaemonPorts`] on the servo
//! thread and [`ClientPorts`] on the thread that uses them.
//!

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod cleanup;
mod client_ports;
mod config;
mod daemon_ports;
mod error;
mod relay;
mod services;

pub use cleanup::{remove_dead_nodes, DeadNodeCleanup};
pub use client_ports::{ClientPorts, ClientRole, CONTROLLER_ESTIMATE_BUFFER};
pub use config::{IpcConfig, IpcLimits, MAX_ROOT_BYTES};
pub use daemon_ports::DaemonPorts;
pub use error::{IpcError, IpcSetupError};
pub use relay::WakerSetup;
