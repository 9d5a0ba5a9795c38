//! User units end to end: the daemon's `[units]` reach the Rust and C APIs and stampctl,
//! `stampctl status` shows values in them, and `stampctl pid --in-units` takes its set point
//! in them (a 25 mm step at 0.25 mm per count moves the motor 100 counts); both recording
//! writers (the daemon's `[record]`, `stampctl log`) note them in meta.toml's `[source]`.

use std::time::Duration;

use crate::harness::{json_output, pid_step_args, run, stampctl_cmd, Daemon, Sandbox, MOTOR_GAINS};
use shm_schema::Units;
use stampd_client::{stampd_close, stampd_open, stampd_units, stampd_wait, Client, ClientRole};
use stampd_client::{WaitMode, STAMPD_OK, STAMPD_WAIT_EVENT};

const UNITS: &str = "[units]\nname = \"mm\"\nper_count = 0.25\noffset = 10.0\n";

fn daemon_with_units(sb: &Sandbox) -> Daemon {
    daemon_with_units_and(sb, "")
}

fn daemon_with_units_and(sb: &Sandbox, more: &str) -> Daemon {
    let config = sb.lockstep_motor_config(20, &format!("{UNITS}{more}"));
    Daemon::start(sb, &config)
}

#[test]
fn the_rust_and_c_apis_get_the_configured_units() {
    let sb = Sandbox::new("units-api");
    let _d = daemon_with_units(&sb);
    let expected = Units::new("mm", 0.25, 10.0).unwrap();

    let mut client = Client::open(sb.ipc(), ClientRole::default()).unwrap();
    client.wait(Duration::from_secs(10), WaitMode::Event).unwrap();
    assert_eq!(client.units().unwrap(), expected);
    assert_eq!(client.units().unwrap().position(4.0), 11.0);

    let prefix = std::ffi::CString::new(sb.prefix.clone()).unwrap();
    let root = std::ffi::CString::new(sb.root().display().to_string()).unwrap();
    let mut c = std::ptr::null_mut();
    let mut sample = shm_schema::EstimateSample::default();
    let mut units = Units::default();
    // SAFETY: valid strings and out pointers; the client is closed once.
    unsafe {
        assert_eq!(stampd_open(prefix.as_ptr(), root.as_ptr(), 0, &mut c), STAMPD_OK);
        assert_eq!(stampd_wait(c, 10_000_000_000, STAMPD_WAIT_EVENT, &mut sample), STAMPD_OK);
        assert_eq!(stampd_units(c, &mut units), STAMPD_OK);
        stampd_close(c);
    }
    assert_eq!(units, expected);
}

#[test]
fn a_daemon_without_units_gives_counts() {
    let sb = Sandbox::new("units-none");
    let config = sb.config("stampd.toml", "[device]\nbackend = \"sim\"\n");
    let _d = Daemon::start(&sb, &config);
    let mut client = Client::open(sb.ipc(), ClientRole::default()).unwrap();
    client.wait(Duration::from_secs(10), WaitMode::Event).unwrap();
    assert_eq!(client.units().unwrap(), Units::default());
    let j = json_output(&run(stampctl_cmd(&sb, "status", &["--json"]), Duration::from_secs(60)));
    assert_eq!(j["units"]["name"], "counts", "{j}");
}

#[test]
fn stampctl_shows_units_and_pid_takes_its_set_point_in_them() {
    let sb = Sandbox::new("units-pid");
    let _d = daemon_with_units(&sb);
    let before =
        json_output(&run(stampctl_cmd(&sb, "status", &["--json"]), Duration::from_secs(60)));
    assert_eq!(before["units"]["name"], "mm", "{before}");
    assert_eq!(before["units"]["per_count"], 0.25, "{before}");
    let start = before["estimate"]["position"].as_f64().unwrap();
    let start_mm = before["estimate"]["position_units"].as_f64().unwrap();
    assert!((start_mm - (10.0 + 0.25 * start)).abs() < 1e-9, "{before}");

    let pid = json_output(&run(
        stampctl_cmd(&sb, "pid", &{
            let mut more = MOTOR_GAINS.to_vec();
            more.push("--in-units");
            pid_step_args("25", &more)
        }),
        Duration::from_secs(120),
    ));
    // The step was 100 counts (25 mm): the whole run saw it, and the end settled on it.
    assert!(pid["tracking"]["max_abs"].as_f64().unwrap() >= 99.0, "{pid}");
    assert!(pid["tracking"]["max_abs"].as_f64().unwrap() < 101.0, "{pid}");
    assert!(pid["settled"]["max_abs"].as_f64().unwrap() < 2.0, "{pid}");

    let text = run(stampctl_cmd(&sb, "status", &[]), Duration::from_secs(60));
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("in mm: position "), "{text}");
    assert!(text.contains(" mm/s"), "{text}");
}

#[test]
fn bad_units_are_refused_by_name() {
    let sb = Sandbox::new("units-bad");
    for (bad, key) in [
        ("per_count = 0.0", "units.per_count"),
        ("name = \"\"", "units.name"),
        ("offset = nan", "units.offset"),
    ] {
        let config = sb.config("bad.toml", &format!("[units]\n{bad}\n"));
        let mut cmd = std::process::Command::new(crate::harness::stampd());
        cmd.arg("--check-config").arg(&config);
        let out = run(cmd, Duration::from_secs(60));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains(key), "{bad}: {err}");
    }
}

#[test]
fn both_recording_writers_note_the_units_and_keep_counts() {
    let sb = Sandbox::new("units-rec");
    let by_daemon = sb.path("daemon-rec");
    let record = format!("[record]\ndir = \"{}\"\n", by_daemon.display());
    let mut d = daemon_with_units_and(&sb, &record);
    let by_log = sb.path("log-rec");
    let log_arg = by_log.display().to_string();
    let log = json_output(&run(
        stampctl_cmd(&sb, "log", &["--out", &log_arg, "--duration", "0.5", "--json"]),
        Duration::from_secs(60),
    ));
    assert!(log["cycles"].as_u64().unwrap() > 0, "{log}");
    d.stop();

    let expected = Units::new("mm", 0.25, 10.0).unwrap();
    for (dir, writer) in [(&by_daemon, "stampd [record]"), (&by_log, "stampctl log")] {
        let rec = recording::Recording::read(dir).unwrap();
        let source = &rec.meta.source;
        assert_eq!(source.extra["writer"].as_str(), Some(writer));
        assert_eq!(recorder::noted_units(source), Some(expected), "{writer}");
        let text = std::fs::read_to_string(dir.join("meta.toml")).unwrap();
        assert!(text.contains("units_name = \"mm\""), "{writer}: {text}");
        assert!(!rec.cycles.is_empty(), "{writer}: the recording still reads, with rows");
    }
}
