//! The servo loop's [`Publisher`] over iceoryx2: the IPC layer's [`DaemonPorts`].

use std::time::{Duration, Instant};

use crate::config::Config;
use crate::publisher::{PublishError, Publisher};
use ipc::{DaemonPorts, IpcConfig, IpcError};
use shm_schema::{Command, EstimateSample, RawSnapshot, Stats};

impl From<IpcError> for PublishError {
    fn from(e: IpcError) -> Self {
        match e {
            IpcError::Loan => PublishError::NoSlot,
            _ => PublishError::Transport,
        }
    }
}

impl Publisher for DaemonPorts {
    fn publish_estimate(&mut self, sample: &EstimateSample) -> Result<(), PublishError> {
        Ok(DaemonPorts::publish_estimate(self, sample)?)
    }

    /// Finished in shared memory, right before the send.
    fn publish_estimate_finished(
        &mut self,
        sample: &mut EstimateSample,
        finish: &mut dyn FnMut(&mut EstimateSample),
    ) -> Result<(), PublishError> {
        *sample = DaemonPorts::publish_estimate_finished(self, sample, finish)?;
        Ok(())
    }

    fn publish_raw(&mut self, raw: &RawSnapshot) -> Result<(), PublishError> {
        Ok(DaemonPorts::publish_raw(self, raw)?)
    }

    fn publish_stats(&mut self, stats: &Stats) -> Result<(), PublishError> {
        Ok(DaemonPorts::publish_stats(self, stats)?)
    }

    fn take_latest_command(&mut self) -> Option<Command> {
        DaemonPorts::take_latest_command(self)
    }

    fn controller_attached(&self) -> bool {
        DaemonPorts::controller_attached(self)
    }

    /// The default lockstep wait, plus connecting new subscribers: a controller that just
    /// attached has not received the estimate it must answer until the publisher connects
    /// to it (otherwise the first exchange stalls for the whole timeout).
    fn wait_command(&mut self, cycle: u64, timeout: Duration) -> Option<Command> {
        let start = Instant::now();
        loop {
            // A failed connection is retried on the next round.
            let _ = DaemonPorts::update_connections(self);
            if let Some(c) = DaemonPorts::take_latest_command(self) {
                if c.cycle_answered >= cycle {
                    return Some(c);
                }
            }
            if !DaemonPorts::controller_attached(self) || start.elapsed() >= timeout {
                return None;
            }
            std::thread::yield_now();
        }
    }

    fn estimate_subscribers(&self) -> u32 {
        self.estimate_subscribers() as u32
    }

    fn relay_lost(&self) -> u64 {
        DaemonPorts::relay_lost(self)
    }

    fn raw_subscribers(&self) -> u32 {
        DaemonPorts::raw_subscribers(self) as u32
    }
}

/// The daemon's ports under `config`'s `[ipc]`, with its `[units]` published (once; new
/// clients get them as the service's history), and its relay thread scheduled from
/// `[realtime]` ([`waker_thread_setup`](crate::realtime::waker_thread_setup)).
pub fn open_ports(config: &Config) -> Result<DaemonPorts, String> {
    let units = config.units.to_units().map_err(|(key, reason)| format!("{key}: {reason}"))?;
    let waker = crate::realtime::waker_thread_setup(&config.realtime);
    let mut ports =
        DaemonPorts::with_waker_setup(&ipc_config(config), waker).map_err(|e| e.to_string())?;
    ports.publish_units(&units).map_err(|e| format!("publishing the units: {e}"))?;
    Ok(ports)
}

/// The IPC configuration of a daemon configuration (`[ipc]`).
pub fn ipc_config(config: &Config) -> IpcConfig {
    let mut ipc = IpcConfig::with_prefix(&config.ipc.prefix);
    if !config.ipc.root.is_empty() {
        ipc.root = Some(config.ipc.root.clone().into());
    }
    ipc
}
