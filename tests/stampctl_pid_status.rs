//! `stampctl pid` holds a step on the simulated motor; `stampctl status` reports a running
//! daemon and one that was killed as gone.

use std::time::Duration;

use crate::harness::{json_output, pid_step_args, run, stampctl_cmd, Daemon, Sandbox, MOTOR_GAINS};

#[test]
fn pid_holds_a_position_step_on_the_simulated_motor() {
    let sb = Sandbox::new("pid");
    let rec = sb.path("rec");
    // The virtual backend in lockstep: each cycle waits for the controller's answer, so the
    // closed loop does not depend on how fast this machine is. The daemon records the
    // simulator's true position beside every cycle.
    let config = sb.lockstep_motor_config(500, &format!("[record]\ndir = \"{}\"\n", rec.display()));
    let mut d = Daemon::start(&sb, &config);
    // An absolute step from 0 to 100 counts: the set point does not depend on the estimate.
    let mut more = MOTOR_GAINS.to_vec();
    more.push("--absolute");
    let cmd = stampctl_cmd(&sb, "pid", &pid_step_args("100", &more));
    let j = json_output(&run(cmd, Duration::from_secs(120)));
    let settled = &j["settled"];
    // Stated error: over the last 0.5 s of a 100-count step, |e| < 2 counts, rms < 1 count,
    // as pid sees it on its estimate.
    assert!(settled["max_abs"].as_f64().unwrap() < 2.0, "{j}");
    assert!(settled["rms"].as_f64().unwrap() < 1.0, "{j}");
    assert!(settled["count"].as_u64().unwrap() >= 400, "{j}");
    // The step did happen: the whole run saw the full error.
    assert!(j["tracking"]["max_abs"].as_f64().unwrap() >= 99.0, "{j}");
    assert_eq!(j["restarts"], 0, "{j}");

    // The same bound judged by the simulator's true position, not by the estimate the
    // controller acts on: an estimate that is off makes pid settle off the set point.
    d.stop();
    let (max_abs, rms, n) = settled_on_the_truth(&rec, 100.0, 500);
    assert_eq!(n, 500, "controlled cycles with a truth row");
    assert!(max_abs < 2.0, "true error over the last 0.5 s: max {max_abs}");
    assert!(rms < 1.0, "true error over the last 0.5 s: rms {rms}");
}

/// The largest and the rms true error from `target` over the last `window` cycles that
/// had a controller, and how many were judged: from the daemon's recording in `dir` and
/// the simulator's truth beside it.
fn settled_on_the_truth(dir: &std::path::Path, target: f64, window: usize) -> (f64, f64, usize) {
    let rec = recording::Recording::read(dir).unwrap();
    let truth = recording::Truth::read(dir).unwrap();
    let x_true: std::collections::HashMap<u64, f64> =
        truth.cycles.iter().map(|c| (c.cycle, c.x_true)).collect();
    let controlled: Vec<u64> = rec
        .cycles
        .iter()
        .filter(|c| c.flags.is_some_and(|f| f & shm_schema::FLAG_NO_CONTROLLER == 0))
        .map(|c| c.cycle)
        .collect();
    let errors: Vec<f64> = controlled[controlled.len().saturating_sub(window)..]
        .iter()
        .filter_map(|k| x_true.get(k))
        .map(|x| x - target)
        .collect();
    let max_abs = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    (max_abs, rms, errors.len())
}

#[test]
fn pid_rejects_bad_gains_with_the_argument_named() {
    let sb = Sandbox::new("pid-bad");
    let out = run(stampctl_cmd(&sb, "pid", &["--limit", "0"]), Duration::from_secs(30));
    testkit::assert_failure_says(&out, "--limit");
}

#[test]
fn status_reports_a_running_daemon_and_a_killed_one_as_gone() {
    let sb = Sandbox::new("status");
    let config = sb.config("stampd.toml", "[loop]\nrate_hz = 500.0\nstats_every = 50\n");
    let mut d = Daemon::start(&sb, &config);
    let j = json_output(&run(stampctl_cmd(&sb, "status", &["--json"]), Duration::from_secs(60)));
    assert_eq!(j["running"], true, "{j}");
    assert_eq!(j["stats"]["rate_hz"], 500.0, "{j}");
    assert!(j["estimate"]["cycle"].as_u64().is_some(), "{j}");

    d.kill9();
    let out = run(stampctl_cmd(&sb, "status", &["--json"]), Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(3), "a gone daemon exits with 3");
    let j: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert_eq!(j["running"], false, "{j}");
    let text = run(stampctl_cmd(&sb, "status", &[]), Duration::from_secs(60));
    assert!(String::from_utf8_lossy(&text.stdout).contains("not running"));
}

#[test]
fn pid_holds_a_velocity_through_reversals() {
    let sb = Sandbox::new("pid-velocity");
    let config = sb.lockstep_motor_config(500, "");
    let _d = Daemon::start(&sb, &config);
    // ±2000 counts/s, reversing every 0.5 s; the last 0.3 s are 0.2 s after a reversal.
    let cmd = stampctl_cmd(
        &sb,
        "pid",
        &[
            "--mode",
            "velocity",
            "--kp",
            "0.0005",
            "--ki",
            "0.01",
            "--profile",
            "reversal",
            "--amplitude",
            "2000",
            "--frequency",
            "1",
            "--duration",
            "2",
            "--settle-window",
            "0.3",
            "--json",
        ],
    );
    let j = json_output(&run(cmd, Duration::from_secs(120)));
    assert_eq!(j["unit"], "counts/s");
    // Stated error: within 1 % of the speed (20 counts/s), rms within 0.5 %.
    assert!(j["settled"]["max_abs"].as_f64().unwrap() < 20.0, "{j}");
    assert!(j["settled"]["rms"].as_f64().unwrap() < 10.0, "{j}");
    // A reversal is a 4000 counts/s jump of the setpoint.
    assert!(j["tracking"]["max_abs"].as_f64().unwrap() > 3000.0, "{j}");
}

#[test]
fn pid_stops_on_sigterm_with_a_summary_and_zero_volts() {
    use shm_schema::{FLAG_NO_CONTROLLER, NO_CYCLE};
    use stampd_client::{Client, ClientRole, WaitMode};

    let sb = Sandbox::new("pid-term");
    let scenario = sb.motor_scenario();
    let config = sb.config(
        "stampd.toml",
        &format!(
            "[device]\nscenario = \"{}\"\n[loop]\nrate_hz = 1000.0\n[output]\nwatchdog_cycles = 1000\n",
            scenario.display()
        ),
    );
    let _d = Daemon::start(&sb, &config);
    let mut watcher = Client::open(sb.ipc(), ClientRole::default()).unwrap();
    let mut cmd = stampctl_cmd(
        &sb,
        "pid",
        // Given gains: SIGTERM lands in the control loop, not in the identification.
        &["--kp", "0.01", "--kd", "0.0004", "--profile", "constant", "--offset", "50", "--json"],
    );
    let child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until its commands drive the DAC, then stop it.
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    loop {
        let s = watcher.wait(Duration::from_secs(5), WaitMode::Event).unwrap();
        if s.command_volts != 0.0 {
            break;
        }
        assert!(std::time::Instant::now() < deadline, "the controller never drove the DAC");
    }
    // SAFETY: signalling our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    // pid's own 0 V: the first sample without a command to apply (`command_cycle` NO_CYCLE,
    // after its COMMAND_ZERO) comes while it is still attached. Had it left without it, the
    // daemon's 0 V on detaching would come first, flagged NO_CONTROLLER. No watchdog
    // involved (1000 cycles).
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    let first_zero = loop {
        assert!(std::time::Instant::now() < deadline, "the DAC never went to 0 V");
        match watcher.receive_estimate().unwrap() {
            Some(s) if s.command_cycle == NO_CYCLE => break s,
            // Read as they come (while pid exits): the subscriber's buffer is short.
            Some(_) => (),
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    };
    assert_eq!(first_zero.command_volts, 0.0);
    assert_eq!(
        first_zero.flags & FLAG_NO_CONTROLLER,
        0,
        "the daemon zeroed the DAC on detaching, not pid: {first_zero:?}"
    );
    let out = crate::harness::wait_output(child, Duration::from_secs(30));
    let j = json_output(&out);
    assert!(j["commands"].as_u64().unwrap() > 0, "{j}");
}
