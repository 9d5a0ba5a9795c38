//! The C API: its error paths called directly, and `examples/c/pid.c` compiled with `cc`
//! against `stampd.h` and `libstampd_client.a`, closing the loop on the simulated motor
//! through the real daemon.

use std::ffi::{CStr, CString};
use std::process::Command;
use std::time::Duration;

use crate::harness::{library_dir, run, Daemon, Sandbox};
use shm_schema::EstimateSample;
use stampd_client::{
    stampd_close, stampd_latest, stampd_open, stampd_status_str, stampd_wait,
    STAMPD_INVALID_ARGUMENT, STAMPD_NO_DAEMON, STAMPD_OK, STAMPD_WAIT_EVENT,
};

#[test]
fn bad_arguments_and_a_missing_daemon_get_their_codes() {
    let sb = Sandbox::new("c-errors");
    let prefix = CString::new(sb.prefix.clone()).unwrap();
    let root = CString::new(sb.root().display().to_string()).unwrap();
    let mut client = std::ptr::null_mut();
    // SAFETY: valid strings, a valid out pointer, and null where the API allows it.
    unsafe {
        assert_eq!(
            stampd_open(prefix.as_ptr(), root.as_ptr(), 0, std::ptr::null_mut()),
            STAMPD_INVALID_ARGUMENT
        );
        assert_eq!(stampd_open(prefix.as_ptr(), root.as_ptr(), 0, &mut client), STAMPD_NO_DAEMON);
        assert!(client.is_null());
        let mut s = EstimateSample::default();
        assert_eq!(stampd_wait(client, 1, STAMPD_WAIT_EVENT, &mut s), STAMPD_INVALID_ARGUMENT);
        assert_eq!(stampd_latest(client, &mut s), STAMPD_INVALID_ARGUMENT);
        stampd_close(client);
    }
    for code in [STAMPD_OK, STAMPD_NO_DAEMON, STAMPD_INVALID_ARGUMENT, 42] {
        // SAFETY: stampd_status_str returns a static NUL-terminated string.
        let text = unsafe { CStr::from_ptr(stampd_status_str(code)) };
        assert!(!text.to_bytes().is_empty());
    }
}

#[test]
fn the_c_pid_example_holds_a_step_on_the_simulated_motor() {
    let sb = Sandbox::new("c-pid");
    let staticlib = library_dir("libstampd_client.a").join("libstampd_client.a");
    assert!(
        staticlib.exists(),
        "{} is missing: `cargo build -p client-lib` builds it",
        staticlib.display()
    );
    let manifest = crate::harness::client_lib_dir();
    let exe = sb.path("pid_c");
    let mut cc = Command::new("cc");
    cc.args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(manifest.join("../shm-schema/include"))
        .arg(manifest.join("examples/c/pid.c"))
        .arg(&staticlib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe);
    let built = run(cc, Duration::from_secs(120));
    assert!(built.status.success(), "cc failed: {}", String::from_utf8_lossy(&built.stderr));

    let config = sb.lockstep_motor_config(500, "stats_every = 100\n");
    let _d = Daemon::start(&sb, &config);
    let mut pid = Command::new(&exe);
    pid.arg(&sb.prefix).arg(sb.root()).args(["1500", "100"]);
    let out = run(pid, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let field = |name: &str| -> f64 {
        let rest = stdout.split(&format!("{name}=")).nth(1).unwrap();
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    // The last quarter (1.125 s to 1.5 s after a 100-count step): within 2 counts, mean
    // within 0.5 counts (friction and cogging are the disturbances the integral removes).
    assert!(field("max_error") < 2.0, "{stdout}");
    assert!(field("mean_error").abs() < 0.5, "{stdout}");
    assert!(stdout.contains("daemon: 1000.0 Hz"), "{stdout}");
}

#[test]
fn the_c_example_links_against_the_shared_library_too() {
    let sb = Sandbox::new("c-shared");
    let dir = library_dir("libstampd_client.so");
    assert!(
        dir.join("libstampd_client.so").exists(),
        "libstampd_client.so is missing: `cargo build -p client-lib` builds it"
    );
    let manifest = crate::harness::client_lib_dir();
    let exe = sb.path("pid_so");
    let mut cc = Command::new("cc");
    cc.args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(manifest.join("../shm-schema/include"))
        .arg(manifest.join("examples/c/pid.c"))
        .arg("-L")
        .arg(&dir)
        .arg(format!("-Wl,-rpath,{}", dir.display()))
        .args(["-lstampd_client", "-lm", "-o"])
        .arg(&exe);
    let built = run(cc, Duration::from_secs(120));
    assert!(built.status.success(), "cc failed: {}", String::from_utf8_lossy(&built.stderr));
    // No daemon under this prefix: the library's status text comes back.
    let mut pid = Command::new(&exe);
    pid.arg(&sb.prefix).arg(sb.root()).args(["10", "1"]);
    let out = run(pid, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("stampd_open: no stampd serves this prefix"), "{err}");
}
