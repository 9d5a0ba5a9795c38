//! The C API of `shm-schema/include/stampd.h`, over [`Client`].
//!
//! Every function checks its pointers for null and returns a status code; none panics
//! across the boundary (no call here can panic).

#![allow(non_camel_case_types)]

use core::ffi::{c_char, c_int, CStr};
use core::time::Duration;
use std::path::PathBuf;

use shm_schema::{EstimateSample, Stats, Units, DEFAULT_PREFIX};

use crate::{Client, ClientError, ClientRole, IpcConfig, WaitMode};

/// `stampd_status_t`: the return codes of the C API (a C enum, passed as `int`).
pub type stampd_status_t = c_int;

/// Success.
pub const STAMPD_OK: stampd_status_t = 0;
/// No new estimate within the timeout.
pub const STAMPD_TIMEOUT: stampd_status_t = 1;
/// Nothing received yet.
pub const STAMPD_NO_DATA: stampd_status_t = 2;
/// `stampd_answer`: sent, but after the estimate's command deadline (same-cycle mode): the
/// daemon applies it at the next cycle.
pub const STAMPD_LATE: stampd_status_t = 3;
/// No daemon serves this prefix (or it is gone).
pub const STAMPD_NO_DAEMON: stampd_status_t = -1;
/// Another controller holds the command service.
pub const STAMPD_CONTROLLER_BUSY: stampd_status_t = -2;
/// A null pointer, a bad prefix or root, or a command from a client that is not the
/// controller.
pub const STAMPD_INVALID_ARGUMENT: stampd_status_t = -3;
/// The daemon's types are another layout version.
pub const STAMPD_INCOMPATIBLE: stampd_status_t = -4;
/// iceoryx2 failed.
pub const STAMPD_IPC_ERROR: stampd_status_t = -5;

/// `stampd_wait` mode: block on the daemon's estimate event.
pub const STAMPD_WAIT_EVENT: c_int = 0;
/// `stampd_wait` mode: busy-poll for the lowest latency.
pub const STAMPD_WAIT_SPIN: c_int = 1;

/// An open connection (`stampd_client_t`, opaque to C).
#[derive(Debug)]
pub struct stampd_client_t {
    client: Client,
}

fn status_of(e: &ClientError) -> stampd_status_t {
    match e {
        ClientError::NoDaemon { .. } | ClientError::DaemonGone => STAMPD_NO_DAEMON,
        ClientError::ControllerBusy { .. } => STAMPD_CONTROLLER_BUSY,
        ClientError::Incompatible(_) => STAMPD_INCOMPATIBLE,
        ClientError::InvalidArgument(_) | ClientError::NotController => STAMPD_INVALID_ARGUMENT,
        ClientError::Timeout => STAMPD_TIMEOUT,
        ClientError::Setup(_) | ClientError::Ipc(_) => STAMPD_IPC_ERROR,
    }
}

/// A C string argument: `None` for null, `Err` when it is not UTF-8.
///
/// # Safety
/// `s` is null or a NUL-terminated string valid for the call.
unsafe fn opt_str<'a>(s: *const c_char) -> Result<Option<&'a str>, ()> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller passes a valid NUL-terminated string.
    let c = unsafe { CStr::from_ptr(s) };
    c.to_str().map(Some).map_err(|_| ())
}

/// Connects to the daemon serving `prefix` (null: the default prefix) under iceoryx2 root
/// `root` (null: the default); with `controller` != 0 also takes the command service.
///
/// # Safety
/// `prefix` and `root` are null or NUL-terminated strings; `out` is null or points to
/// writable storage for a pointer.
#[no_mangle]
pub unsafe extern "C" fn stampd_open(
    prefix: *const c_char,
    root: *const c_char,
    controller: c_int,
    out: *mut *mut stampd_client_t,
) -> stampd_status_t {
    if out.is_null() {
        return STAMPD_INVALID_ARGUMENT;
    }
    // SAFETY: the caller passes valid strings or null.
    let (Ok(prefix), Ok(root)) = (unsafe { opt_str(prefix) }, unsafe { opt_str(root) }) else {
        return STAMPD_INVALID_ARGUMENT;
    };
    let mut config = IpcConfig::with_prefix(prefix.unwrap_or(DEFAULT_PREFIX));
    config.root = root.map(PathBuf::from);
    let role = ClientRole { raw: false, controller: controller != 0 };
    match Client::open(config, role) {
        Ok(client) => {
            let boxed = Box::new(stampd_client_t { client });
            // SAFETY: `out` is non-null and writable (the caller's contract).
            unsafe { out.write(Box::into_raw(boxed)) };
            STAMPD_OK
        }
        Err(e) => status_of(&e),
    }
}

/// Waits at most `timeout_ns` for an estimate newer than the last one returned and copies
/// the newest to `*out`. Does not allocate.
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed; `out` is null or writable.
#[no_mangle]
pub unsafe extern "C" fn stampd_wait(
    client: *mut stampd_client_t,
    timeout_ns: u64,
    mode: c_int,
    out: *mut EstimateSample,
) -> stampd_status_t {
    let mode = match mode {
        STAMPD_WAIT_EVENT => WaitMode::Event,
        STAMPD_WAIT_SPIN => WaitMode::Spin,
        _ => return STAMPD_INVALID_ARGUMENT,
    };
    let timeout = Duration::from_nanos(timeout_ns);
    // SAFETY: the caller's contract, which is `copy_out`'s.
    unsafe { copy_out(client, out, |c| c.wait(timeout, mode).map(Some)) }
}

/// Copies the newest estimate received so far to `*out` (`STAMPD_NO_DATA` before the first).
///
/// # Safety
/// As for [`stampd_wait`].
#[no_mangle]
pub unsafe extern "C" fn stampd_latest(
    client: *mut stampd_client_t,
    out: *mut EstimateSample,
) -> stampd_status_t {
    // SAFETY: the caller's contract, which is `copy_out`'s.
    unsafe { copy_out(client, out, Client::latest) }
}

/// Sends a command answering the estimate of cycle `cycle_answered` (controllers only).
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed.
#[no_mangle]
pub unsafe extern "C" fn stampd_send_command(
    client: *mut stampd_client_t,
    cycle_answered: u64,
    volts: f64,
    flags: u32,
) -> stampd_status_t {
    // SAFETY: the caller's contract.
    let Some(c) = (unsafe { client.as_mut() }) else {
        return STAMPD_INVALID_ARGUMENT;
    };
    match c.client.send_command(cycle_answered, volts, flags) {
        Ok(()) => STAMPD_OK,
        Err(e) => status_of(&e),
    }
}

/// Answers the estimate `*estimate` with `volts` (enabled): `STAMPD_OK` when sent before
/// its command deadline (or in the next-cycle mode), `STAMPD_LATE` when sent after it.
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed; `estimate` is null or points
/// to a readable estimate.
#[no_mangle]
pub unsafe extern "C" fn stampd_answer(
    client: *mut stampd_client_t,
    estimate: *const EstimateSample,
    volts: f64,
) -> stampd_status_t {
    // SAFETY: the caller's contract.
    let (Some(c), Some(e)) = (unsafe { client.as_mut() }, unsafe { estimate.as_ref() }) else {
        return STAMPD_INVALID_ARGUMENT;
    };
    match c.client.answer(e, volts) {
        Ok(true) => STAMPD_OK,
        Ok(false) => STAMPD_LATE,
        Err(e) => status_of(&e),
    }
}

/// Copies the newest statistics to `*out` (`STAMPD_NO_DATA` before the first).
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed; `out` is null or writable.
#[no_mangle]
pub unsafe extern "C" fn stampd_stats(
    client: *mut stampd_client_t,
    out: *mut Stats,
) -> stampd_status_t {
    // SAFETY: the caller's contract, which is `copy_out`'s.
    unsafe { copy_out(client, out, Client::stats) }
}

/// Copies the daemon's units (its `[units]` configuration) to `*out`. They arrive with the
/// first estimate; before it, plain counts (scale 1, offset 0, named "counts").
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed; `out` is null or writable.
#[no_mangle]
pub unsafe extern "C" fn stampd_units(
    client: *mut stampd_client_t,
    out: *mut Units,
) -> stampd_status_t {
    // SAFETY: the caller's contract, which is `copy_out`'s.
    unsafe { copy_out(client, out, |c| c.units().map(Some)) }
}

/// Copies what `get` gives the client to `*out`: `STAMPD_OK`, `STAMPD_NO_DATA` when it
/// gives nothing (`*out` untouched), the error's status, or `STAMPD_INVALID_ARGUMENT` for a
/// null pointer (`get` then not called).
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed; `out` is null or writable.
unsafe fn copy_out<T>(
    client: *mut stampd_client_t,
    out: *mut T,
    get: impl FnOnce(&mut Client) -> Result<Option<T>, ClientError>,
) -> stampd_status_t {
    // SAFETY: the caller's contract.
    let Some(c) = (unsafe { client.as_mut() }) else {
        return STAMPD_INVALID_ARGUMENT;
    };
    if out.is_null() {
        return STAMPD_INVALID_ARGUMENT;
    }
    match get(&mut c.client) {
        Ok(Some(value)) => {
            // SAFETY: `out` is non-null and writable.
            unsafe { out.write(value) };
            STAMPD_OK
        }
        Ok(None) => STAMPD_NO_DATA,
        Err(e) => status_of(&e),
    }
}

/// Closes the connection and frees it (null: nothing).
///
/// # Safety
/// `client` is null or from [`stampd_open`] and not closed yet; it is invalid afterwards.
#[no_mangle]
pub unsafe extern "C" fn stampd_close(client: *mut stampd_client_t) {
    if !client.is_null() {
        // SAFETY: `client` came from `Box::into_raw` in `stampd_open` and is closed once.
        drop(unsafe { Box::from_raw(client) });
    }
}

/// A static description of a status code.
#[no_mangle]
pub extern "C" fn stampd_status_str(status: stampd_status_t) -> *const c_char {
    let text: &'static CStr = match status {
        STAMPD_OK => c"ok",
        STAMPD_TIMEOUT => c"no new estimate within the timeout",
        STAMPD_NO_DATA => c"nothing received yet",
        STAMPD_LATE => c"answered after the command deadline: applied at the next cycle",
        STAMPD_NO_DAEMON => c"no stampd serves this prefix (or it is gone)",
        STAMPD_CONTROLLER_BUSY => c"another controller holds the command service",
        STAMPD_INVALID_ARGUMENT => {
            c"invalid argument (null pointer, bad prefix or root, not the controller)"
        }
        STAMPD_INCOMPATIBLE => c"the daemon's types are another layout version",
        STAMPD_IPC_ERROR => c"iceoryx2 failed",
        _ => c"unknown stampd status",
    };
    text.as_ptr()
}
