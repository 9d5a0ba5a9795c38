//! What a host-side register access can fail with.

/// Why a register access failed. Small and `Copy`, so a real-time caller can keep it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// No register answers at this address.
    #[error("no register at address {addr:#06x}")]
    UnknownAddress {
        /// The address accessed.
        addr: u16,
    },
    /// A 32-bit read at an address that is not the base of a register (the high half of a
    /// 32-bit register).
    #[error(
        "address {addr:#06x} is the high word of a 32-bit register; read the long at {base:#06x}"
    )]
    Misaligned {
        /// The address accessed.
        addr: u16,
        /// The register's base address.
        base: u16,
    },
    /// A write to a read-only register.
    #[error("register at address {addr:#06x} is read-only")]
    ReadOnly {
        /// The address written.
        addr: u16,
    },
    /// A read of a write-only register (the freeze register).
    #[error("register at address {addr:#06x} is write-only")]
    WriteOnly {
        /// The address read.
        addr: u16,
    },
    /// A value the register does not accept (for example trigger mode `3`).
    #[error("value {value:#06x} is not valid for the register at address {addr:#06x}")]
    InvalidValue {
        /// The address written.
        addr: u16,
        /// The value refused.
        value: u16,
    },
    /// The USB transfer failed; the access had no effect. Retrying may succeed.
    #[error("USB transfer failed")]
    TransferFailed,
    /// The device is not connected.
    #[error("device disconnected")]
    Disconnected,
    /// A plant-side call named a channel the device does not have.
    #[error("no channel {channel} (the device has channels 0 and 1)")]
    NoSuchChannel {
        /// The channel index given.
        channel: usize,
    },
}
