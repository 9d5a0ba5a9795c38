//! The real `stampd` binary: start, publish, stop on SIGTERM with the DAC at 0 V; the
//! sd_notify protocol against a fake NOTIFY_SOCKET; `--check-config`. Every wait has a
//! timeout; nothing depends on how fast the machine is.

use std::io::Read;
use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::process::{Child, Command, Output};
use std::time::Duration;

const STAMPD: &str = env!("CARGO_BIN_EXE_stampd");
const TIMEOUT: Duration = Duration::from_secs(60);

/// Waits for the child, killing it after `TIMEOUT`.
fn wait_with_timeout(child: Child) -> Output {
    testkit::wait_within(child, TIMEOUT, "stampd")
}

fn sigterm(child: &Child) {
    // SAFETY: plain kill(2) on our own child.
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    assert_eq!(rc, 0);
}

fn recv(socket: &UnixDatagram) -> String {
    let mut buf = [0u8; 512];
    let n = socket.recv(&mut buf).expect("a notify message within the timeout");
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

/// `stampd` with its services isolated under a unique prefix and a private iceoryx2 root.
fn stampd(dir: &Path, name: &str) -> Command {
    let mut cmd = Command::new(STAMPD);
    cmd.args(["--prefix", &format!("stampd-test/{}-{name}", std::process::id())])
        .arg("--ipc-root")
        .arg(dir.join("iox"));
    cmd
}

fn notify_socket(dir: &Path) -> UnixDatagram {
    let socket = UnixDatagram::bind(dir.join("notify")).unwrap();
    socket.set_read_timeout(Some(TIMEOUT)).unwrap();
    socket
}

/// Starts `cmd` (output piped) with `NOTIFY_SOCKET` naming `socket` (bound by
/// [`notify_socket`] in `dir`) and waits for its READY=1.
fn spawn_until_ready(cmd: &mut Command, dir: &Path, socket: &UnixDatagram) -> Child {
    let child = testkit::spawn_piped(cmd.env("NOTIFY_SOCKET", dir.join("notify")));
    let ready = recv(socket);
    assert!(ready.starts_with("READY=1"), "{ready}");
    child
}

#[test]
fn starts_publishes_notifies_and_stops_on_sigterm_with_the_dac_at_zero() {
    let dir = tempfile::tempdir().unwrap();
    let socket = notify_socket(dir.path());
    let rec = dir.path().join("rec");
    // READY=1 comes after the first published cycle, then watchdog pings while it runs.
    let child = spawn_until_ready(
        stampd(dir.path(), "sigterm")
            .args(["--backend", "sim", "--no-rt", "--record"])
            .arg(&rec)
            .env("WATCHDOG_USEC", "100000")
            .env_remove("WATCHDOG_PID"),
        dir.path(),
        &socket,
    );
    for _ in 0..2 {
        assert_eq!(recv(&socket), "WATCHDOG=1");
    }
    sigterm(&child);
    let mut stopping = recv(&socket);
    while stopping == "WATCHDOG=1" {
        stopping = recv(&socket);
    }
    assert_eq!(stopping, "STOPPING=1");
    let out = wait_with_timeout(child);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(stdout.contains("DAC at 0.000 V"), "{stdout}");
    // It published: the recording holds the cycles, at 700 counts/s on channel 1.
    let recording = recording::Recording::read(&rec).unwrap();
    assert!(recording.cycles.len() >= 3, "{}", recording.cycles.len());
    let last = recording.cycles.last().unwrap();
    let t = last.t as f64 / 20e6;
    let x = last.x_est.unwrap();
    assert!((x - 700.0 * t).abs() < 2.0, "x {x} at {t} s");
    assert!(stderr.contains("best effort"), "{stderr}");
}

#[test]
fn sigint_also_stops_it_and_max_cycles_ends_a_virtual_run() {
    let dir = tempfile::tempdir().unwrap();
    let child = testkit::spawn_piped(stampd(dir.path(), "virtual").args([
        "--backend",
        "virtual",
        "--no-rt",
        "--max-cycles",
        "2000",
    ]));
    let out = wait_with_timeout(child);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("stopped after 2000 cycles"), "{stdout}");

    let socket = notify_socket(dir.path());
    let child =
        spawn_until_ready(stampd(dir.path(), "sigint").args(["--no-rt"]), dir.path(), &socket);
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let out = wait_with_timeout(child);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("DAC at 0.000 V"));
}

#[test]
fn check_config_names_the_key_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[loop]\nrate_hz = 50000.0\n").unwrap();
    let out = Command::new(STAMPD).arg("--check-config").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("loop.rate_hz") && stderr.contains("out of range"), "{stderr}");

    let good = Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/stampd.toml");
    let out = Command::new(STAMPD).arg("--check-config").arg(&good).output().unwrap();
    testkit::assert_success(&out);

    // A bad override is an error too, naming the key.
    let out = Command::new(STAMPD).args(["--rate", "5", "--no-rt"]).output().unwrap();
    assert!(!out.status.success());
    let mut stderr = String::new();
    out.stderr.as_slice().read_to_string(&mut stderr).unwrap();
    assert!(stderr.contains("loop.rate_hz"), "{stderr}");
}

#[test]
fn require_rt_fails_clearly_when_real_time_is_disabled() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, "[realtime]\nenabled = false\nrequire = true\n").unwrap();
    let child = testkit::spawn_piped(stampd(dir.path(), "require-rt").arg("--config").arg(&cfg));
    let out = wait_with_timeout(child);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("real-time scheduling required"), "{stderr}");
}

/// `systemd-analyze`, or `None` where it is not installed; under CI (`CI=true`, where
/// `.ci/run` installs it) a missing one is a failure, not a skip.
fn systemd_analyze() -> Option<()> {
    match Command::new("systemd-analyze").arg("--version").output() {
        Ok(probe) => {
            assert!(probe.status.success());
            Some(())
        }
        Err(e) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "systemd-analyze is required under CI (.ci/run installs it): {e}"
            );
            eprintln!("systemd-analyze not installed: unit not verified");
            None
        }
    }
}

fn deploy(file: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy").join(file)
}

#[test]
fn the_systemd_unit_verifies_where_systemd_analyze_is_installed() {
    if systemd_analyze().is_none() {
        return;
    }
    let unit = std::fs::read_to_string(deploy("stampd.service")).unwrap();
    for key in [
        "Type=notify",
        "WatchdogSec=",
        "LimitRTPRIO=",
        "LimitMEMLOCK=",
        "RemoveIPC=no",
        "User=stampd",
        "NoNewPrivileges=yes",
        "CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK",
        "AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK",
        "RestrictAddressFamilies=AF_UNIX",
    ] {
        assert!(unit.contains(key), "{key}");
    }
    // Verify against the binary just built.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stampd.service");
    std::fs::write(&path, unit.replace("/usr/local/bin/stampd", STAMPD)).unwrap();
    let out =
        Command::new("systemd-analyze").args(["verify", "--man=no"]).arg(&path).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && stderr.trim().is_empty(), "{stderr}");
}

/// The exposure score of `systemd-analyze security --offline=yes` is at most 3.0.
#[test]
fn the_systemd_unit_scores_at_most_3_in_systemd_analyze_security() {
    if systemd_analyze().is_none() {
        return;
    }
    let out = Command::new("systemd-analyze")
        .args(["security", "--offline=yes"])
        .arg(deploy("stampd.service"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.contains("Overall exposure level"))
        .unwrap_or_else(|| panic!("no score in:\n{stdout}"));
    let score: f64 = line
        .rsplit(':')
        .next()
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("unparsable score line {line:?}"));
    assert!(score <= 3.0, "{line}");
}

/// sysusers.d and tmpfiles.d create the user, the group and the directories the unit names.
#[test]
fn sysusers_and_tmpfiles_create_the_user_and_the_directories_the_unit_uses() {
    let sysusers = std::fs::read_to_string(deploy("stampd.sysusers")).unwrap();
    assert!(sysusers.lines().any(|l| l.starts_with("u stampd ")), "{sysusers}");
    let tmpfiles = std::fs::read_to_string(deploy("stampd.tmpfiles")).unwrap();
    let unit = std::fs::read_to_string(deploy("stampd.service")).unwrap();
    let config = std::fs::read_to_string(deploy("stampd.toml")).unwrap();
    // The iceoryx2 root the shipped configuration names is made, for the stampd group.
    let root = config
        .lines()
        .find_map(|l| l.strip_prefix("root = \""))
        .and_then(|r| r.strip_suffix('"'))
        .filter(|r| !r.is_empty());
    if let Some(root) = root {
        assert!(
            tmpfiles
                .lines()
                .any(|l| l.starts_with("d ") && l.contains(root) && l.contains("stampd stampd")),
            "{root} not in {tmpfiles}"
        );
        assert!(unit.contains(root), "the unit must let the daemon write {root}");
    }
}

/// hw-sim-ffi's `libhw_sim.so`, built with the tests (a dev-dependency).
fn hw_sim_library() -> std::path::PathBuf {
    testkit::beside_test_binary("libhw_sim.so")
}

/// A vendor-backend daemon on hw-sim's library whose `tdOpen` fails loudly ("hw-sim
/// tdOpen: ..." on stderr): whether the device was opened shows in its output.
fn vendor_daemon(dir: &Path, prefix: &str) -> Output {
    let mut cmd = Command::new(STAMPD);
    cmd.args(["--backend", "vendor", "--no-rt", "--prefix", prefix])
        .arg("--vendor-library")
        .arg(hw_sim_library())
        .arg("--ipc-root")
        .arg(dir.join("iox"))
        .env(hw_sim_ffi::DEVICE_ENV, dir.join("no-such-device.toml"))
        .env_remove(hw_sim_ffi::SCENARIO_ENV)
        .env_remove("NOTIFY_SOCKET");
    wait_with_timeout(testkit::spawn_piped(&mut cmd))
}

#[test]
fn a_second_daemon_on_the_same_services_is_refused_before_it_opens_the_device() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = format!("stampd-test/{}-second", std::process::id());
    // Without a first daemon, the vendor daemon opens the device (and fails there).
    let alone = vendor_daemon(dir.path(), &format!("{prefix}-alone"));
    let stderr = String::from_utf8_lossy(&alone.stderr);
    assert!(!alone.status.success());
    assert!(stderr.contains("hw-sim tdOpen"), "{stderr}");

    let socket = notify_socket(dir.path());
    let first = spawn_until_ready(
        Command::new(STAMPD)
            .args(["--no-rt", "--prefix", &prefix])
            .arg("--ipc-root")
            .arg(dir.path().join("iox")),
        dir.path(),
        &socket,
    );
    let second = vendor_daemon(dir.path(), &prefix);
    sigterm(&first);
    let first = wait_with_timeout(first);
    assert!(first.status.success());
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success());
    assert!(stderr.contains("another stampd already publishes"), "{stderr}");
    assert!(!stderr.contains("hw-sim tdOpen"), "the device was opened:\n{stderr}");
}
