//! Status codes of the vendor calls (`tdOpen`, `tdGetLong`, ...): `0` is success, negative
//! values are errors.
//!
//! The thesis gives the calls but not their codes: these are the simulator's choices
//! (`libhw_sim.so` returns them). The daemon's vendor backend takes the transfer and
//! disconnection codes as configurable defaults (its `VendorSymbols`) for a real
//! library with other numbers.

use core::ffi::c_int;

/// Success.
pub const TD_OK: c_int = 0;
/// No device is open (call `tdOpen` first).
pub const TD_ERR_NOT_OPEN: c_int = -1;
/// `tdOpen` while a device is already open; the open one is kept.
pub const TD_ERR_ALREADY_OPEN: c_int = -2;
/// An output pointer is null.
pub const TD_ERR_NULL_POINTER: c_int = -3;
/// No register at the address.
pub const TD_ERR_UNKNOWN_ADDRESS: c_int = -4;
/// Write to a read-only register, or read of a write-only one.
pub const TD_ERR_ACCESS: c_int = -5;
/// A value the register does not accept.
pub const TD_ERR_INVALID_VALUE: c_int = -6;
/// 32-bit read at the high word of a 32-bit register.
pub const TD_ERR_MISALIGNED: c_int = -7;
/// USB transfer failed (retry may succeed).
pub const TD_ERR_TRANSFER: c_int = -8;
/// Device disconnected.
pub const TD_ERR_DISCONNECTED: c_int = -9;
/// `tdOpen`: the configuration (environment variables, files) is invalid.
pub const TD_ERR_CONFIG: c_int = -10;
/// An internal error of the simulator (a caught panic).
pub const TD_ERR_INTERNAL: c_int = -11;
