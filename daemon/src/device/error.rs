//! What a device access can fail with.

/// Why a device access failed: small and `Copy`, so the loop can keep and publish it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// A transfer failed; retrying may succeed.
    #[error("device transfer failed")]
    Transfer,
    /// The device is not connected.
    #[error("device disconnected")]
    Disconnected,
    /// The device refused an access to a register (wrong address or access): a register
    /// map that does not match the device.
    #[error("device refused access to register {addr:#06x}")]
    Register {
        /// The address accessed.
        addr: u16,
    },
    /// The vendor library returned a status this daemon does not know.
    #[error("vendor call {call} returned status {status}")]
    Vendor {
        /// Which call.
        call: &'static str,
        /// Its status.
        status: i32,
    },
    /// The vendor library is not loaded or a symbol is missing.
    #[error("vendor library unavailable")]
    Unavailable,
}
