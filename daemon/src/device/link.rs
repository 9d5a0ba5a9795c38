//! [`Link`]: what a [`Device`](super::Device) and the [`RegisterBus`](super::RegisterBus)
//! under it both have: a connection to get back after an error, and a clock that may be
//! virtual.

use super::DeviceError;

/// The connection to the device and its clock.
pub trait Link: Send {
    /// Tries to get a working connection again after an error (a bus: close and reopen, or
    /// a probe).
    fn reconnect(&mut self) -> Result<(), DeviceError>;
    /// Virtual-clock backends: moves the device's time to `t_ns` since the loop started.
    /// Real-time backends ignore it.
    fn set_virtual_time(&mut self, _t_ns: u64) {}
    /// Whether the device runs on the virtual clock (the loop then runs back to back).
    fn is_virtual(&self) -> bool {
        false
    }
    /// Simulated backends: the true position of both encoder disks, counts.
    fn truth(&self) -> Option<[f64; 2]> {
        None
    }
}
