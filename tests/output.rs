//! What a person reads: the daemon's log has no colour codes when it does not go to a
//! terminal (journald, a pipe, a file), and stampctl takes `--ipc-root` like stampd.

use std::process::{Command, Stdio};
use std::time::Duration;

use crate::harness::{run, stampctl_cmd, stampd, Sandbox};

#[test]
fn the_daemon_log_into_a_pipe_has_no_colour_codes() {
    let sb = Sandbox::new("no-colour");
    let config = sb.config(
        "stampd.toml",
        "[device]\nbackend = \"virtual\"\n[loop]\nmax_cycles = 20\n",
    );
    let mut cmd = Command::new(stampd());
    cmd.arg("-c")
        .arg(&config)
        .arg("--no-rt")
        .stdin(Stdio::null());
    let out = run(cmd, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("INFO"), "no log lines to look at: {err}");
    assert!(!err.contains('\x1b'), "colour codes in a pipe: {err:?}");
}

#[test]
fn stampctl_takes_the_same_ipc_root_option_as_stampd() {
    let sb = Sandbox::new("ipc-root");
    let mut cmd = stampctl_cmd(&sb, "status", &["--wait", "0.2"]);
    // The sandbox passes --root (the old name); --ipc-root must name the same thing.
    cmd.args(["--ipc-root", &sb.root().display().to_string()]);
    let both = run(cmd, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&both.stderr);
    assert!(err.contains("--ipc-root"), "{err}");
    let mut cmd = Command::new(crate::harness::stampctl());
    cmd.args(["status", "--prefix", &sb.prefix, "--ipc-root"])
        .arg(sb.root())
        .args(["--wait", "0.2"]);
    let out = run(cmd, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(3), "no daemon there: exit 3");
    assert!(String::from_utf8_lossy(&out.stdout).contains("not running"));
}
