//! The `vendor` backend against `libhw_sim.so` (the package hw-sim-ffi), which exports the vendor library's C ABI
//! (`tdOpen`, `tdPutWord`, `tdGetLong`, ...) over a simulator on the monotonic clock.
//!
//! One test function: the library holds one global device per process.

use std::path::PathBuf;
use std::process::Command;

use daemon::{
    Config, Device, LoopSettings, MemoryPublisher, MonotonicTimer, RegisterMap, ServoLoop,
    VendorDevice, VendorSymbols, FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED,
};

/// hw-sim-ffi's `libhw_sim.so`, built with this test (a dev-dependency).
fn library() -> PathBuf {
    testkit::beside_test_binary("libhw_sim.so")
}

/// The first register access that fails (well after the loop's start-up accesses) and how
/// many fail in a row.
const FAULT_FIRST: u64 = 3000;
const FAULT_ACCESSES: u64 = 2000;

fn settings() -> LoopSettings {
    let mut s = LoopSettings::from_config(&Config::default());
    s.reconnect_initial_cycles = 2;
    s.reconnect_max_cycles = 16;
    s
}

fn run(
    device: VendorDevice,
    cycles: usize,
) -> ServoLoop<VendorDevice, MemoryPublisher, MonotonicTimer> {
    let mut servo =
        ServoLoop::new(settings(), device, MemoryPublisher::new(cycles), MonotonicTimer::new(0))
            .unwrap();
    for _ in 0..cycles {
        servo.run_cycle();
    }
    servo
}

#[test]
fn the_vendor_backend_drives_hw_sims_c_abi() {
    let lib = library();
    std::env::remove_var(hw_sim_ffi::DEVICE_ENV);
    std::env::remove_var(hw_sim_ffi::SCENARIO_ENV);

    // A missing symbol names its configuration key.
    let bad = VendorSymbols { get_long: "tdGetLongg".into(), ..VendorSymbols::default() };
    let err = VendorDevice::load(&lib, &bad, RegisterMap::default()).unwrap_err().to_string();
    assert!(err.contains("device.vendor.symbols.get_long") && err.contains("tdGetLongg"), "{err}");
    let err = VendorDevice::load(
        &PathBuf::from("/nonexistent/libx.so"),
        &VendorSymbols::default(),
        RegisterMap::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("device.vendor.library"), "{err}");

    // The default world: channel 1 at 700 counts/s, channel 2 at 35 000 counts/s.
    let dev = VendorDevice::load(&lib, &VendorSymbols::default(), RegisterMap::default()).unwrap();
    let mut servo = run(dev, 300);
    let last = *servo.publisher().estimates().last().unwrap();
    assert_eq!(last.flags & FLAG_DEVICE_ERROR, 0);
    assert!((last.velocity - 700.0).abs() < 7.0, "{}", last.velocity);
    let t = last.freeze_ticks as f64 / 20e6;
    assert!((last.position - 700.0 * t).abs() < 0.1, "{} at {t} s", last.position);
    assert!((last.reference_count as f64 - 35_000.0 * t).abs() <= 1.0);
    // The DAC register is written and read back through the library.
    servo.device_mut().write_dac(2.5).unwrap();
    assert!((servo.device_mut().read_dac().unwrap() - 2.5).abs() < 1e-3);
    assert_eq!(servo.safe_stop().unwrap(), 0.0);
    drop(servo);

    // Read failures for a window of register accesses: safe output, then recovery. Counted
    // in accesses, not in time: the simulator runs on the monotonic clock, so a time window
    // would hold a cycle or none depending on how fast this machine runs the loop through it.
    let (dir, device_toml) = testkit::temp_file(
        "device.toml",
        &format!(
            "[[faults]]\nwhen = {{ access = {{ first = {FAULT_FIRST}, count = {FAULT_ACCESSES} }} }}\nfault = \"read_failure\"\n"
        ),
    );
    std::env::set_var(hw_sim_ffi::DEVICE_ENV, &device_toml);
    let dev = VendorDevice::load(&lib, &VendorSymbols::default(), RegisterMap::default()).unwrap();
    std::env::remove_var(hw_sim_ffi::DEVICE_ENV);
    let servo = run(dev, 400);
    let samples: Vec<_> = servo.publisher().estimates().copied().collect();
    let failed = samples.iter().filter(|s| s.flags & FLAG_DEVICE_ERROR != 0).count();
    assert!(failed > 0, "the fault window produced no error");
    for s in samples.iter().filter(|s| s.flags & FLAG_DEVICE_ERROR != 0) {
        assert_eq!(s.command_volts, 0.0);
    }
    assert!(samples.iter().any(|s| s.flags & FLAG_DEVICE_RECONNECTED != 0));
    let last = samples.last().unwrap();
    assert_eq!(last.flags & FLAG_DEVICE_ERROR, 0);
    assert!((last.velocity - 700.0).abs() < 7.0, "{}", last.velocity);
    drop(servo);

    // The real binary on the vendor backend.
    let out = Command::new(env!("CARGO_BIN_EXE_stampd"))
        .args(["--backend", "vendor", "--no-rt", "--max-cycles", "200"])
        .args(["--prefix", &format!("stampd-test/{}-vendor", std::process::id())])
        .arg("--ipc-root")
        .arg(dir.path().join("iox"))
        .arg("--vendor-library")
        .arg(&lib)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout.contains("stopped after 200 cycles") && stdout.contains("DAC at 0.000 V"),
        "{stdout}"
    );
}
