//! What can go wrong in the IPC layer: at set-up (rich, allocating) and per cycle (small,
//! `Copy`).

use std::path::PathBuf;

/// Why a hot-path call failed. Never allocates; the loop counts these and carries on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum IpcError {
    /// No sample could be loaned: every preallocated chunk is in use (subscribers hold
    /// them) or the shared memory is exhausted.
    #[error("no shared-memory sample could be loaned")]
    Loan,
    /// The sample could not be delivered (a corrupted connection or an interrupted call).
    #[error("the sample could not be sent")]
    Send,
    /// The estimate event could not be signalled.
    #[error("the estimate event could not be notified")]
    Notify,
    /// Receiving failed (a connection to a publisher could not be established).
    #[error("receiving from the service failed")]
    Receive,
    /// Waiting on the estimate event failed (interrupted by a signal, or an internal error).
    #[error("waiting for the estimate event failed")]
    Wait,
    /// A command was sent by a client opened without the controller role.
    #[error("this client is not the controller: open it with `ClientRole::controller`")]
    NotController,
}

/// Why the ports could not be set up. Names the service and the reason.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum IpcSetupError {
    /// The service prefix does not make a valid iceoryx2 service name.
    #[error("invalid service prefix `{prefix}`: {reason}")]
    InvalidPrefix {
        /// The prefix given.
        prefix: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The iceoryx2 root path is not usable.
    #[error("invalid iceoryx2 root path `{}`: {reason}", path.display())]
    InvalidRoot {
        /// The path given.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A limit in the configuration is out of range.
    #[error("invalid IPC limit `{key}`: {reason}")]
    InvalidLimit {
        /// The configuration key.
        key: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// This process may not use iceoryx2's files under the root path: the daemon's files
    /// are its user's alone (iceoryx2 0.10 creates every resource owner-only).
    #[error(
        "permission denied on {} (running as uid {uid}): iceoryx2's files are the daemon's \
         user's alone; run this client as that user (for example `sudo -u stampd ...`, \
         README: Permissions)",
        path.display()
    )]
    PermissionDenied {
        /// The directory or service that could not be used.
        path: PathBuf,
        /// This process's effective user id.
        uid: u32,
    },
    /// The iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node: {0}")]
    Node(String),
    /// A service could not be opened or created.
    #[error("cannot open or create service `{service}`: {reason}")]
    Service {
        /// The full service name.
        service: String,
        /// The iceoryx2 failure.
        reason: String,
    },
    /// The service exists with other types: the peer was built against another
    /// `shm-schema` version.
    #[error("service `{service}` has incompatible types or settings (another stampd version?): {reason}")]
    Incompatible {
        /// The full service name.
        service: String,
        /// The iceoryx2 failure.
        reason: String,
    },
    /// No daemon serves this prefix (a client opened a service that does not exist).
    #[error("no stampd serves `{service}`: start the daemon first, with the same prefix and iceoryx2 root")]
    NoDaemon {
        /// The full service name.
        service: String,
    },
    /// Another daemon already publishes under this prefix.
    #[error("another stampd already publishes on `{service}`: use another prefix or stop it")]
    AlreadyRunning {
        /// The full service name.
        service: String,
    },
    /// Another controller already holds the command service.
    #[error("another controller is attached to `{service}`: only one command publisher at a time")]
    ControllerBusy {
        /// The full service name.
        service: String,
    },
    /// A port (publisher, subscriber, notifier, listener) could not be created.
    #[error("cannot create a {port} on `{service}`: {reason}")]
    Port {
        /// What kind of port.
        port: &'static str,
        /// The full service name.
        service: String,
        /// The iceoryx2 failure.
        reason: String,
    },
    /// Listing the nodes for dead-node cleanup failed.
    #[error("cannot list the iceoryx2 nodes for dead-node cleanup: {0}")]
    Cleanup(String),
}
