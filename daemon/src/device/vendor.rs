//! The `vendor` backend: the MicroGiant vendor library, loaded with `libloading` at start.
//!
//! Tested against hw-sim's cdylib (`libhw_sim.so`), which exports the same C ABI.

use std::ffi::c_int;
use std::path::{Path, PathBuf};

use libloading::Library;
use serde::{Deserialize, Serialize};

use super::{DeviceError, Link, RegisterBus, RegisterDevice, RegisterMap};

/// Names of the library's entry points, and the status codes that mean a retryable
/// transfer error and a disconnect.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VendorSymbols {
    /// `int open(void)`.
    pub open: String,
    /// `int close(void)`.
    pub close: String,
    /// `int put_word(uint16 addr, uint16 value)`.
    pub put_word: String,
    /// `int set_bits_word(uint16 addr, uint16 mask)`.
    pub set_bits_word: String,
    /// `int get_long(uint16 addr, uint32 *value)`.
    pub get_long: String,
    /// Status returned for a failed transfer.
    pub transfer_status: i32,
    /// Status returned when the device is disconnected.
    pub disconnected_status: i32,
}

impl Default for VendorSymbols {
    fn default() -> Self {
        VendorSymbols {
            open: "tdOpen".into(),
            close: "tdClose".into(),
            put_word: "tdPutWord".into(),
            set_bits_word: "tdSetBitsWord".into(),
            get_long: "tdGetLong".into(),
            transfer_status: microgiant::td_status::TD_ERR_TRANSFER,
            disconnected_status: microgiant::td_status::TD_ERR_DISCONNECTED,
        }
    }
}

/// Why the vendor library could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum VendorLoadError {
    /// The library could not be loaded.
    #[error("device.vendor.library {path:?}: cannot load: {}", chain(error))]
    Load {
        /// The path given.
        path: PathBuf,
        /// The loader's error (in the message, not a `source`: it would be printed twice).
        error: libloading::Error,
    },
    /// A symbol is missing.
    #[error(
        "device.vendor.symbols.{key}: symbol {name:?} not found in {path:?}: {}",
        chain(error)
    )]
    Symbol {
        /// The configuration key.
        key: &'static str,
        /// The symbol name.
        name: String,
        /// The library.
        path: PathBuf,
        /// The loader's error (in the message, not a `source`: it would be printed twice).
        error: libloading::Error,
    },
    /// The open call failed.
    #[error("device.vendor: {name}() returned status {status}")]
    Open {
        /// The open symbol.
        name: String,
        /// Its status.
        status: i32,
    },
}

/// The loader's error with its cause (libloading's message is only "dlopen failed"; the
/// cause holds `dlerror()`'s text).
fn chain(error: &libloading::Error) -> String {
    use std::error::Error;
    match error.source() {
        Some(cause) => format!("{error}: {cause}"),
        None => error.to_string(),
    }
}

type VoidFn = unsafe extern "C" fn() -> c_int;
type PutFn = unsafe extern "C" fn(u16, u16) -> c_int;
type GetLongFn = unsafe extern "C" fn(u16, *mut u32) -> c_int;

/// The vendor library's register calls.
pub struct VendorBus {
    open: VoidFn,
    close: VoidFn,
    put_word: PutFn,
    set_bits_word: PutFn,
    get_long: GetLongFn,
    transfer_status: i32,
    disconnected_status: i32,
    open_now: bool,
    // Keeps the function pointers valid; dropped last.
    _library: Library,
}

impl std::fmt::Debug for VendorBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VendorBus").field("open", &self.open_now).finish()
    }
}

/// The `vendor` backend.
pub type VendorDevice = RegisterDevice<VendorBus>;

fn symbol<T: Copy>(
    lib: &Library,
    key: &'static str,
    name: &str,
    path: &Path,
) -> Result<T, VendorLoadError> {
    // SAFETY: the caller names the C signature `T` the vendor library documents for it.
    let sym = unsafe { lib.get::<T>(name.as_bytes()) };
    sym.map(|s| *s).map_err(|error| VendorLoadError::Symbol {
        key,
        name: name.to_string(),
        path: path.to_path_buf(),
        error,
    })
}

impl VendorBus {
    /// Loads the library at `path`, resolves the symbols and opens the device.
    pub fn load(path: &Path, symbols: &VendorSymbols) -> Result<Self, VendorLoadError> {
        let mut bus = Self::resolve(path, symbols)?;
        bus.open(&symbols.open)?;
        Ok(bus)
    }

    /// Loads the library at `path` and resolves the symbols, without opening the device:
    /// what `stampd --check-config` checks, and what the start does before anything else
    /// can refuse it (another daemon on the same services), so that a refused start never
    /// touches the device.
    pub fn resolve(path: &Path, symbols: &VendorSymbols) -> Result<Self, VendorLoadError> {
        // SAFETY: loading runs the library's initialisers; the operator names the vendor
        // library in the configuration and trusts it like the daemon itself.
        let lib = unsafe { Library::new(path) }
            .map_err(|error| VendorLoadError::Load { path: path.to_path_buf(), error })?;
        Ok(VendorBus {
            open: symbol(&lib, "open", &symbols.open, path)?,
            close: symbol(&lib, "close", &symbols.close, path)?,
            put_word: symbol(&lib, "put_word", &symbols.put_word, path)?,
            set_bits_word: symbol(&lib, "set_bits_word", &symbols.set_bits_word, path)?,
            get_long: symbol(&lib, "get_long", &symbols.get_long, path)?,
            transfer_status: symbols.transfer_status,
            disconnected_status: symbols.disconnected_status,
            open_now: false,
            _library: lib,
        })
    }

    /// Opens the device (the library's `open`, named `name` in the configuration).
    pub fn open(&mut self, name: &str) -> Result<(), VendorLoadError> {
        // SAFETY: `open` has the signature `int(void)`.
        let status = unsafe { (self.open)() };
        if status != 0 {
            return Err(VendorLoadError::Open { name: name.to_string(), status });
        }
        self.open_now = true;
        Ok(())
    }

    /// Whether the device is open.
    pub fn is_open(&self) -> bool {
        self.open_now
    }

    fn check(&self, call: &'static str, status: c_int) -> Result<(), DeviceError> {
        match status {
            0 => Ok(()),
            s if s == self.transfer_status => Err(DeviceError::Transfer),
            s if s == self.disconnected_status => Err(DeviceError::Disconnected),
            status => Err(DeviceError::Vendor { call, status }),
        }
    }
}

impl VendorDevice {
    /// A `vendor` device: the library at `path`, with `symbols` and register `map`.
    pub fn load(
        path: &Path,
        symbols: &VendorSymbols,
        map: RegisterMap,
    ) -> Result<Self, VendorLoadError> {
        Ok(RegisterDevice::new(VendorBus::load(path, symbols)?, map, "vendor"))
    }
}

impl RegisterBus for VendorBus {
    fn put_word(&mut self, addr: u16, value: u16) -> Result<(), DeviceError> {
        // SAFETY: signature `int(UWORD, UWORD)`.
        let status = unsafe { (self.put_word)(addr, value) };
        self.check("put_word", status)
    }

    fn set_bits_word(&mut self, addr: u16, mask: u16) -> Result<(), DeviceError> {
        // SAFETY: signature `int(UWORD, UWORD)`.
        let status = unsafe { (self.set_bits_word)(addr, mask) };
        self.check("set_bits_word", status)
    }

    fn get_long(&mut self, addr: u16) -> Result<u32, DeviceError> {
        let mut value = 0u32;
        // SAFETY: signature `int(UWORD, ULONG*)`; the pointer is valid for the call.
        let status = unsafe { (self.get_long)(addr, &mut value) };
        self.check("get_long", status).map(|()| value)
    }
}

impl Link for VendorBus {
    fn reconnect(&mut self) -> Result<(), DeviceError> {
        if self.open_now {
            // SAFETY: signature `int(void)`; a failing close is fine, we reopen anyway.
            unsafe { (self.close)() };
            self.open_now = false;
        }
        // SAFETY: signature `int(void)`.
        let status = unsafe { (self.open)() };
        self.check("open", status)?;
        self.open_now = true;
        Ok(())
    }
}

impl Drop for VendorBus {
    fn drop(&mut self) {
        if self.open_now {
            // SAFETY: signature `int(void)`; the library is still loaded (field order).
            unsafe { (self.close)() };
        }
    }
}
