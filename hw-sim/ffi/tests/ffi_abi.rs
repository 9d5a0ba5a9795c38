//! The C ABI, loaded from the cdylib with libloading as the daemon's vendor backend will.
//!
//! One test: the library holds one process-wide device and reads the environment, so the
//! steps run in sequence. It uses the monotonic clock but asserts nothing about speed.

// Test helpers: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

use std::ffi::c_int;
use std::path::PathBuf;
use std::time::Duration;

use hw_sim::td_status::*;
use libloading::{Library, Symbol};

type Open = unsafe extern "C" fn() -> c_int;
type PutWord = unsafe extern "C" fn(u16, u16) -> c_int;
type GetWord = unsafe extern "C" fn(u16, *mut u16) -> c_int;
type GetLong = unsafe extern "C" fn(u16, *mut u32) -> c_int;

/// `libhw_sim.so`, which cargo builds with this package's integration tests.
fn cdylib_path() -> PathBuf {
    testkit::beside_test_binary("libhw_sim.so")
}

struct Td<'l> {
    open: Symbol<'l, Open>,
    close: Symbol<'l, Open>,
    put_word: Symbol<'l, PutWord>,
    set_bits_word: Symbol<'l, PutWord>,
    get_word: Symbol<'l, GetWord>,
    get_long: Symbol<'l, GetLong>,
}

impl<'l> Td<'l> {
    fn load(lib: &'l Library) -> Self {
        // SAFETY: the symbols have these signatures (see the crate docs of hw-sim-ffi).
        unsafe {
            Td {
                open: lib.get("tdOpen").unwrap(),
                close: lib.get("tdClose").unwrap(),
                put_word: lib.get("tdPutWord").unwrap(),
                set_bits_word: lib.get("tdSetBitsWord").unwrap(),
                get_word: lib.get("tdGetWord").unwrap(),
                get_long: lib.get("tdGetLong").unwrap(),
            }
        }
    }

    fn open(&self) -> c_int {
        // SAFETY: a symbol of libhw_sim.so with the C ABI's signature (hw-sim/ffi/src/lib.rs); the
        // library outlives `Td`.
        unsafe { (self.open)() }
    }
    fn close(&self) -> c_int {
        // SAFETY: a symbol of libhw_sim.so with the C ABI's signature (hw-sim/ffi/src/lib.rs); the
        // library outlives `Td`.
        unsafe { (self.close)() }
    }
    fn put(&self, addr: u16, value: u16) -> c_int {
        // SAFETY: a symbol of libhw_sim.so with the C ABI's signature (hw-sim/ffi/src/lib.rs); the
        // library outlives `Td`.
        unsafe { (self.put_word)(addr, value) }
    }
    fn set_bits(&self, addr: u16, mask: u16) -> c_int {
        // SAFETY: a symbol of libhw_sim.so with the C ABI's signature (hw-sim/ffi/src/lib.rs); the
        // library outlives `Td`.
        unsafe { (self.set_bits_word)(addr, mask) }
    }
    fn word(&self, addr: u16) -> Result<u16, c_int> {
        let mut value = 0xDEAD;
        // SAFETY: as above; `value` is a valid `u16` for the call to write.
        match unsafe { (self.get_word)(addr, &mut value) } {
            TD_OK => Ok(value),
            status => Err(status),
        }
    }
    fn long(&self, addr: u16) -> Result<u32, c_int> {
        let mut value = 0xDEAD_BEEF;
        // SAFETY: as above; `value` is a valid `u32` for the call to write.
        match unsafe { (self.get_long)(addr, &mut value) } {
            TD_OK => Ok(value),
            status => Err(status),
        }
    }
    fn stamp(&self, hi: u16, lo: u16) -> u64 {
        u64::from(self.long(hi).unwrap()) << 32 | u64::from(self.long(lo).unwrap())
    }
}

#[test]
fn the_c_abi_runs_the_seed_programs_sequence() {
    // SAFETY: loading our own cdylib runs no initialisers beyond Rust's.
    let lib = unsafe { Library::new(cdylib_path().to_str().unwrap()) }.unwrap();
    let td = Td::load(&lib);

    // Nothing open yet.
    assert_eq!(td.long(0xA4), Err(TD_ERR_NOT_OPEN));
    assert_eq!(td.put(0xA2, 1), TD_ERR_NOT_OPEN);
    assert_eq!(td.close(), TD_ERR_NOT_OPEN);

    // Bad configuration is refused.
    let dir = tempfile::tempdir().unwrap();
    std::env::set_var("HW_SIM_SCENARIO", dir.path().join("missing.toml"));
    assert_eq!(td.open(), TD_ERR_CONFIG);
    std::env::remove_var("HW_SIM_SCENARIO");
    let device_toml = dir.path().join("device.toml");
    std::fs::write(&device_toml, "clock_hz = -1.0\n").unwrap();
    std::env::set_var("HW_SIM_DEVICE", &device_toml);
    assert_eq!(td.open(), TD_ERR_CONFIG);

    // A device whose fifth access (the first read below) fails.
    let faults =
        "[[faults]]\nwhen = { access = { first = 4, count = 1 } }\nfault = \"read_failure\"\n";
    std::fs::write(&device_toml, faults).unwrap();
    assert_eq!(td.open(), TD_OK);
    std::env::remove_var("HW_SIM_DEVICE");
    assert_eq!(td.open(), TD_ERR_ALREADY_OPEN);

    // Appendix C.1: trigger mode, status word, skip/delay count, enable.
    assert_eq!(td.put(0x51, 0x0002), TD_OK);
    assert_eq!(td.put(0xB0, 0x0004), TD_OK);
    assert_eq!(td.put(0xB1, 0x0001), TD_OK);
    assert_eq!(td.set_bits(0xB0, 0x0001), TD_OK);
    assert_eq!(td.word(0x51), Err(TD_ERR_TRANSFER), "the scheduled transfer failure");
    assert_eq!(td.word(0x51), Ok(0x0002), "a retry succeeds");
    assert_eq!(td.word(0xB0).map(|w| w & 0x00FF), Ok(0x0005));

    // Let the default plant (700 counts/s on channel 1) make at least 14 transitions.
    std::thread::sleep(Duration::from_millis(25));
    assert_eq!(td.put(0xA2, 0x0001), TD_OK);
    let system_time = td.stamp(0xA4, 0xA6);
    assert!(system_time >= 500_000, "25 ms at 20 MHz at least: {system_time}");

    let counts: Vec<u32> = [0xB2, 0xB8, 0xBE, 0xC4, 0xCA].map(|a| td.long(a).unwrap()).to_vec();
    let stamps: Vec<u64> = [(0xB4, 0xB6), (0xBA, 0xBC), (0xC0, 0xC2), (0xC6, 0xC8), (0xCC, 0xCE)]
        .map(|(hi, lo)| td.stamp(hi, lo))
        .to_vec();
    assert!(counts[4] >= 1, "five stored transitions: {counts:?}");
    for k in 0..4 {
        assert_eq!(counts[k], counts[k + 1] + 1, "register 1 newest, counting up: {counts:?}");
        assert!(stamps[k] > stamps[k + 1], "newer stamps are later: {stamps:?}");
    }
    assert!(stamps[0] <= system_time);
    let qd1 = td.long(0x40).unwrap();
    assert_eq!(qd1, counts[0], "frozen counter and newest stamp agree");
    let qd2 = td.long(0x42).unwrap();
    let skew = i64::from(qd2) - 50 * i64::from(qd1);
    assert!(skew.abs() <= 26, "channel 2 turns 50 times finer: {qd1} vs {qd2}");

    // Frozen values hold while the world moves on.
    std::thread::sleep(Duration::from_millis(5));
    assert_eq!(td.long(0xB2), Ok(counts[0]));
    assert_eq!(td.stamp(0xA4, 0xA6), system_time);
    assert_eq!(td.set_bits(0xA2, 0x0001), TD_OK);
    assert!(td.stamp(0xA4, 0xA6) > system_time);

    // Errors.
    assert_eq!(
        // SAFETY: the C ABI checks the pointer and refuses null (what this tests).
        unsafe { (td.get_long)(0xB2, std::ptr::null_mut()) },
        TD_ERR_NULL_POINTER
    );
    assert_eq!(
        // SAFETY: the C ABI checks the pointer and refuses null (what this tests).
        unsafe { (td.get_word)(0xB2, std::ptr::null_mut()) },
        TD_ERR_NULL_POINTER
    );
    assert_eq!(td.long(0x00), Err(TD_ERR_UNKNOWN_ADDRESS));
    assert_eq!(td.long(0xB3), Err(TD_ERR_MISALIGNED));
    assert_eq!(td.word(0xB3).map(|_| ()), Ok(()));
    assert_eq!(td.put(0xB2, 1), TD_ERR_ACCESS);
    assert_eq!(td.word(0xA2), Err(TD_ERR_ACCESS));
    assert_eq!(td.put(0x51, 7), TD_ERR_INVALID_VALUE);

    assert_eq!(td.close(), TD_OK);
    assert_eq!(td.close(), TD_ERR_NOT_OPEN);
    assert_eq!(td.long(0xA4), Err(TD_ERR_NOT_OPEN));

    // Reopening gives a fresh device with default settings.
    assert_eq!(td.open(), TD_OK);
    assert_eq!(td.long(0xA4), Ok(0), "no freeze yet");
    assert_eq!(td.word(0x51), Ok(0), "normal mode by default");
    assert_eq!(td.close(), TD_OK);

    // A scenario supplies the world and the device settings.
    let scenario = testkit::scenario("tests/cruise-50-rad-s-skip");
    std::env::set_var("HW_SIM_SCENARIO", &scenario);
    assert_eq!(td.open(), TD_OK);
    assert_eq!(td.word(0x52), Ok(1), "channel 2 in skip mode, from the scenario");
    assert_eq!(td.word(0xD1), Ok(9));
    std::thread::sleep(Duration::from_millis(10));
    assert_eq!(td.put(0xA2, 1), TD_OK);
    let qd1 = td.long(0x40).unwrap();
    assert!(qd1 > 0 && qd1 < 1 << 31, "turning forwards: {qd1}");
    let newest = td.stamp(0xB4, 0xB6);
    assert!(newest > 0 && newest <= td.stamp(0xA4, 0xA6));
    assert_eq!(td.close(), TD_OK);
    std::env::remove_var("HW_SIM_SCENARIO");
}
