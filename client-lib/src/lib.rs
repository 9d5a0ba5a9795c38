//! # client-lib: what a stampd controller links
//!
//! A [`Client`] connects to a running `stampd` (found by its service prefix and iceoryx2
//! root), waits for the next estimate — blocking on the daemon's iceoryx2 event
//! ([`WaitMode::Event`]) or spinning for the lowest latency ([`WaitMode::Spin`]), with a
//! timeout — reads the latest estimate and the statistics, sends commands tagged with the
//! cycle they answer, and notices when the daemon is gone ([`ClientError::DaemonGone`]) or
//! restarted ([`Client::restarts`]), and reconnects ([`Client::reconnect`]).
//!
//! The same calls are a C library (this crate builds as a `staticlib` and a `cdylib`,
//! `libstampd_client.a` / `.so`), declared in `shm-schema/include/stampd.h`:
//! `stampd_open`, `stampd_wait`, `stampd_answer`, `stampd_latest`, `stampd_send_command`,
//! `stampd_stats`, `stampd_close`, `stampd_status_str`. `examples/c/pid.c` is a C
//! controller over it, `examples/cpp/` a C++ one built with CMake; `packaging/` holds the
//! pkg-config file and the CMake package. The `cli` feature (on by default) is `stampctl`'s:
//! without it (`--no-default-features`) the library builds with no plotting or CLI crates.
//! The `recorder` feature (part of `cli`) makes a [`Client`] a `recorder::SampleSource`, the
//! logger's source of samples.
//!
//! The `stampctl` binary of this package holds the clients that come with stampd: `pid`
//! (a PID controller), `log` (a lossless recorder), `latency` (a latency measurement run)
//! and `status`.
//!
//! ## Allocation
//! Opening allocates. Per cycle, receiving (wait, latest, stats, raw) allocates nothing;
//! sending a command allocates and frees 48 bytes inside iceoryx2 0.10's sample loan (an
//! `Rc` of the loaned chunk's state; there is no non-allocating send path in 0.10), served
//! by glibc's thread cache. The crate's tests count it. When estimates stop coming,
//! [`Client::wait`] sweeps iceoryx2's dead nodes at most once a second to tell a killed
//! daemon from a slow one; that sweep allocates, but only while no estimate arrives.
//!
//! ## Where the IPC plumbing lives
//! The service names, settings and ports are in the `ipc` crate, shared with the
//! daemon: this crate depends on it and on `shm-schema`, never on the daemon.
//!
//! ## Tests
//! The integration tests spawn the real `stampd` (from the daemon package) and `stampctl`,
//! each with its own iceoryx2 root and prefix. `cargo test --workspace` builds every binary
//! first; `cargo test -p client-lib` alone needs `cargo build -p daemon --bin stampd` (same
//! profile) before, and says so when it is missing. The C example is compiled with `cc`.
//!
//! ## Example
//! A controller's loop, against a daemon's ports opened in the same process for the example
//! (a real controller connects to a running `stampd` the same way):
//! ```
//! use std::time::Duration;
//!
//! use shm_schema::EstimateSample;
//! use stampd_client::{Client, ClientRole, IpcConfig, WaitMode};
//! use ipc::DaemonPorts;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let root = tempfile::tempdir()?; // isolation: a private iceoryx2 root and prefix
//! let mut config = IpcConfig::with_prefix(&format!("stampd-doc/{}", std::process::id()));
//! config.root = Some(root.path().to_path_buf());
//! let mut daemon = DaemonPorts::new(&config)?; // stands in for `stampd`
//!
//! let role = ClientRole { raw: false, controller: true };
//! let mut client = Client::open(config, role)?;
//! daemon.publish_estimate(&EstimateSample { cycle: 3, position: 10.0, ..Default::default() })?;
//!
//! let estimate = client.wait(Duration::from_secs(5), WaitMode::Event)?;
//! let volts = 0.01 * (12.0 - estimate.position); // a P controller towards 12 counts
//! let in_time = client.answer(&estimate, volts)?; // wait, then answer: one cycle's work
//! assert!(in_time, "no command deadline: the daemon runs the next-cycle mode");
//!
//! let command = daemon.take_latest_command().ok_or("no command")?;
//! assert_eq!(command.cycle_answered, 3);
//! assert!((command.volts - 0.02).abs() < 1e-12);
//! # Ok(())
//! # }
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod client;
mod error;
mod ffi;
#[cfg(feature = "recorder")]
mod sample_source;
mod wait_mode;

pub use client::Client;
pub use error::ClientError;
pub use ffi::{
    stampd_answer, stampd_client_t, stampd_close, stampd_latest, stampd_open, stampd_send_command,
    stampd_stats, stampd_status_str, stampd_status_t, stampd_units, stampd_wait,
    STAMPD_CONTROLLER_BUSY, STAMPD_INCOMPATIBLE, STAMPD_INVALID_ARGUMENT, STAMPD_IPC_ERROR,
    STAMPD_LATE, STAMPD_NO_DAEMON, STAMPD_NO_DATA, STAMPD_OK, STAMPD_TIMEOUT, STAMPD_WAIT_EVENT,
    STAMPD_WAIT_SPIN,
};
pub use ipc::{ClientRole, IpcConfig, IpcLimits};
pub use wait_mode::WaitMode;
