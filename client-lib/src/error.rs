//! What can go wrong for a client.

use ipc::{IpcError, IpcSetupError};

/// Why a client call failed. Small and `Copy` on the per-cycle calls; opening carries the
/// IPC layer's detailed reason as its [`source`](std::error::Error::source) (print the
/// chain, `{:#}` with anyhow, to show it).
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
    #[error("the daemon's services are incompatible (another stampd version?)")]
    Incompatible(#[source] IpcSetupError),
    /// The prefix, root or limits given are not usable.
    #[error("invalid client configuration")]
    InvalidArgument(#[source] IpcSetupError),
    /// Setting up the iceoryx2 node or ports failed otherwise.
    #[error("cannot connect to stampd")]
    Setup(#[source] IpcSetupError),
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
            IpcSetupError::NoDaemon { .. } => ClientError::NoDaemon { prefix: prefix.to_string() },
            IpcSetupError::ControllerBusy { .. } => {
                ClientError::ControllerBusy { prefix: prefix.to_string() }
            }
            IpcSetupError::Incompatible { .. } => ClientError::Incompatible(e),
            IpcSetupError::InvalidPrefix { .. }
            | IpcSetupError::InvalidRoot { .. }
            | IpcSetupError::InvalidLimit { .. } => ClientError::InvalidArgument(e),
            e => ClientError::Setup(e),
        }
    }
}
