//! What can go wrong for a client.

use ipc::{IpcError, IpcSetupError};

/// Why a client call failed. Small and `Copy` on the per-cycle calls; opening carries the
/// IPC layer's detailed reason.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ClientError {
    /// No daemon serves this prefix and root (never started, stopped, or killed and swept).
    #[error("no stampd serves `{prefix}`: start the daemon first, with the same prefix and iceoryx2 root")]
    NoDaemon {
        /// The service prefix looked up.
        prefix: String,
    },
    /// Another controller holds the command service.
    #[error("another controller is attached to `{prefix}`: only one command publisher at a time")]
    ControllerBusy {
        /// The service prefix.
        prefix: String,
    },
    /// The daemon's services have other types: it was built against another `shm-schema`.
    #[error("the daemon's services are incompatible (another stampd version?): {0}")]
    Incompatible(String),
    /// The prefix, root or limits given are not usable.
    #[error("invalid client configuration: {0}")]
    InvalidArgument(String),
    /// Setting up the iceoryx2 node or ports failed otherwise.
    #[error("cannot connect to stampd: {0}")]
    Setup(String),
    /// No new estimate arrived within the timeout (the daemon is still there).
    #[error("no new estimate within the timeout")]
    Timeout,
    /// The daemon was connected and is gone: it stopped or was killed. Call
    /// [`Client::reconnect`](crate::Client::reconnect) once a new one runs.
    #[error("the daemon is gone")]
    DaemonGone,
    /// A command was sent by a client opened without the controller role.
    #[error("this client is not the controller")]
    NotController,
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {0}")]
    Ipc(IpcError),
}

impl From<IpcError> for ClientError {
    fn from(e: IpcError) -> Self {
        match e {
            IpcError::NotController => ClientError::NotController,
            e => ClientError::Ipc(e),
        }
    }
}

impl ClientError {
    /// The client-side meaning of a set-up failure under `prefix`.
    pub(crate) fn from_setup(e: IpcSetupError, prefix: &str) -> Self {
        match e {
            IpcSetupError::NoDaemon { .. } => ClientError::NoDaemon {
                prefix: prefix.to_string(),
            },
            IpcSetupError::ControllerBusy { .. } => ClientError::ControllerBusy {
                prefix: prefix.to_string(),
            },
            IpcSetupError::Incompatible { .. } => ClientError::Incompatible(e.to_string()),
            IpcSetupError::InvalidPrefix { .. }
            | IpcSetupError::InvalidRoot { .. }
            | IpcSetupError::InvalidLimit { .. } => ClientError::InvalidArgument(e.to_string()),
            e => ClientError::Setup(e.to_string()),
        }
    }
}
