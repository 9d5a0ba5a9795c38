//! `stampctl pid` is safe out of the box: without gains it identifies the plant and settles
//! a step on the demo's motor with at most 10 % overshoot (judged on the reference
//! encoder); on a plant that ignores the command it stops with 0 V and says why, within
//! 1 s. The daemon runs the virtual backend in lockstep, so nothing here depends on how fast
//! this machine is.

use std::time::Duration;

use crate::harness::{json_output, pid_step_args, run, stampctl_cmd, Daemon, Sandbox};

fn lockstep(sb: &Sandbox, scenario: Option<&std::path::Path>) -> std::path::PathBuf {
    let device = match scenario {
        Some(p) => format!("[device]\nbackend = \"virtual\"\nscenario = \"{}\"\n", p.display()),
        None => "[device]\nbackend = \"virtual\"\n".to_string(),
    };
    sb.config(
        "stampd.toml",
        &format!("{device}[loop]\nrate_hz = 1000.0\nsync = true\nsync_timeout_ms = 500\n"),
    )
}

/// A 100-count step, without gains.
fn step_args() -> Vec<&'static str> {
    pid_step_args("100", &[])
}

#[test]
fn without_gains_pid_identifies_the_demo_motor_and_settles_a_step() {
    let sb = Sandbox::new("pid-ident");
    let scenario = testkit::scenario("demo-motor");
    let _d = Daemon::start(&sb, &lockstep(&sb, Some(&scenario)));
    let out = run(stampctl_cmd(&sb, "pid", &step_args()), Duration::from_secs(120));
    let j = json_output(&out);
    assert_eq!(j["gains"]["source"], "identified", "{j}");
    let gain = j["identified"]["gain_counts_per_s2_per_volt"].as_f64().unwrap();
    // K/J · 400/2π = 0.1/1e-5 · 63.66 = 6.37e5 counts/s² per V.
    assert!((gain / 6.366e5 - 1.0).abs() < 0.1, "{j}");
    let overshoot = j["step"]["overshoot_percent_reference"].as_f64().unwrap();
    assert!(overshoot <= 10.0, "{overshoot} % on the reference encoder: {j}");
    assert!(j["settled"]["max_abs"].as_f64().unwrap() < 5.0, "{j}");
    assert!(j["tracking"]["max_abs"].as_f64().unwrap() >= 99.0, "the step happened: {j}");
    assert!(j["stopped"].is_null(), "{j}");
}

#[test]
fn without_gains_pid_refuses_a_plant_that_ignores_the_command() {
    let sb = Sandbox::new("pid-ignore");
    // No scenario: the daemon's default world, a prescribed motion.
    let _d = Daemon::start(&sb, &lockstep(&sb, None));
    let out = run(stampctl_cmd(&sb, "pid", &step_args()), Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("does not respond to the command"), "{stderr}");
    assert!(stderr.contains("DAC at 0 V"), "{stderr}");
}

#[test]
fn with_gains_the_supervisor_stops_a_plant_that_ignores_the_command_within_1_s() {
    let sb = Sandbox::new("pid-ignore-gains");
    let _d = Daemon::start(&sb, &lockstep(&sb, None));
    let mut args = step_args();
    args.extend(["--kp", "0.02"]);
    let out = run(stampctl_cmd(&sb, "pid", &args), Duration::from_secs(60));
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let j: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let why = j["stopped"].as_str().unwrap();
    assert!(why.contains("does not respond"), "{j}");
    assert!(why.contains("DAC at 0 V"), "{j}");
    // One command per 1 ms cycle: stopped within 1 s of device time.
    assert!(j["commands"].as_u64().unwrap() < 1000, "{j}");
}

#[test]
fn velocity_mode_requires_gains() {
    let sb = Sandbox::new("pid-vel");
    let out = run(
        stampctl_cmd(&sb, "pid", &["--mode", "velocity", "--connect-timeout", "0.1"]),
        Duration::from_secs(30),
    );
    testkit::assert_failure_says(&out, "velocity mode needs explicit gains");
}
