//! Removing what crashed processes left behind, so that a client killed with `kill -9`
//! never needs a daemon restart.

use iceoryx2::node::{Node, NodeCleanupFailure, NodeState};
use iceoryx2::prelude::CallbackProgression;

use super::services::Ipc;
use super::{IpcConfig, IpcSetupError};

/// What one dead-node sweep did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeadNodeCleanup {
    /// Dead nodes found (their process is gone, their resources were not released).
    pub dead: usize,
    /// Dead nodes whose resources (ports, service registrations, shared memory) were removed.
    pub removed: usize,
    /// Nodes that could not be inspected or cleaned (another user's, or being cleaned by
    /// another process right now).
    pub failed: usize,
}

/// Finds every dead iceoryx2 node under `config`'s root and removes its stale resources: a
/// dead controller's command publisher slot is freed, so a new controller can attach.
///
/// Allocates and touches the file system: call it at start-up and from a housekeeping
/// thread (every second or so), never from the servo loop. It needs no node of its own.
pub fn remove_dead_nodes(config: &IpcConfig) -> Result<DeadNodeCleanup, IpcSetupError> {
    let iox = config.iceoryx_config()?;
    let mut dead = Vec::new();
    let mut report = DeadNodeCleanup::default();
    Node::<Ipc>::list(&iox, |state| {
        match state {
            NodeState::Dead(view) => dead.push(view),
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => report.failed += 1,
            NodeState::Alive(_) => (),
        }
        CallbackProgression::Continue
    })
    .map_err(|e| IpcSetupError::Cleanup(format!("{e:?}")))?;
    report.dead = dead.len();
    for view in dead {
        // A failure is not fatal: the next sweep retries.
        match view.try_remove_stale_resources() {
            Ok(()) | Err(NodeCleanupFailure::ResourcesAlreadyCleanedUp) => report.removed += 1,
            Err(_) => report.failed += 1,
        }
    }
    Ok(report)
}
