//! `stampctl pid` holds a step on the simulated motor; `stampctl status` reports a running
//! daemon and one that was killed as gone.

mod common;

use std::time::Duration;

use common::{json_output, run, stampctl_cmd, Daemon, Sandbox};

#[test]
fn pid_holds_a_position_step_on_the_simulated_motor() {
    let sb = Sandbox::new("pid");
    let scenario = sb.motor_scenario();
    // The virtual backend in lockstep: each cycle waits for the controller's answer, so the
    // closed loop does not depend on how fast this machine is.
    let config = sb.config(
        "stampd.toml",
        &format!(
            "[device]\nbackend = \"virtual\"\nscenario = \"{}\"\n[loop]\nrate_hz = 1000.0\nsync = true\nsync_timeout_ms = 500\n",
            scenario.display()
        ),
    );
    let _d = Daemon::start(&sb, &config);
    let cmd = stampctl_cmd(
        &sb,
        "pid",
        &[
            "--kp",
            "0.01",
            "--ki",
            "0.07",
            "--kd",
            "0.0004",
            "--profile",
            "step",
            "--amplitude",
            "100",
            "--at",
            "0.1",
            "--duration",
            "1.5",
            "--settle-window",
            "0.5",
            "--json",
        ],
    );
    let j = json_output(&run(cmd, Duration::from_secs(120)));
    let settled = &j["settled"];
    // Stated error: over the last 0.5 s of a 100-count step, |e| < 2 counts, rms < 1 count.
    assert!(settled["max_abs"].as_f64().unwrap() < 2.0, "{j}");
    assert!(settled["rms"].as_f64().unwrap() < 1.0, "{j}");
    assert!(settled["count"].as_u64().unwrap() >= 400, "{j}");
    // The step did happen: the whole run saw the full error.
    assert!(j["tracking"]["max_abs"].as_f64().unwrap() >= 99.0, "{j}");
    assert_eq!(j["restarts"], 0, "{j}");
}

#[test]
fn pid_rejects_bad_gains_with_the_argument_named() {
    let sb = Sandbox::new("pid-bad");
    let out = run(
        stampctl_cmd(&sb, "pid", &["--limit", "0"]),
        Duration::from_secs(30),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--limit"), "{err}");
}

#[test]
fn status_reports_a_running_daemon_and_a_killed_one_as_gone() {
    let sb = Sandbox::new("status");
    let config = sb.config("stampd.toml", "[loop]\nrate_hz = 500.0\nstats_every = 50\n");
    let mut d = Daemon::start(&sb, &config);
    let j = json_output(&run(
        stampctl_cmd(&sb, "status", &["--json"]),
        Duration::from_secs(60),
    ));
    assert_eq!(j["running"], true, "{j}");
    assert_eq!(j["stats"]["rate_hz"], 500.0, "{j}");
    assert!(j["estimate"]["cycle"].as_u64().is_some(), "{j}");

    d.kill9();
    let out = run(
        stampctl_cmd(&sb, "status", &["--json"]),
        Duration::from_secs(60),
    );
    assert_eq!(out.status.code(), Some(3), "a gone daemon exits with 3");
    let j: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert_eq!(j["running"], false, "{j}");
    let text = run(stampctl_cmd(&sb, "status", &[]), Duration::from_secs(60));
    assert!(String::from_utf8_lossy(&text.stdout).contains("not running"));
}
