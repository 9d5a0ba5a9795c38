//! What a person reads: the daemon's log has no colour codes when it does not go to a
//! terminal (journald, a pipe, a file), stampctl takes `--ipc-root` like stampd, and every
//! binary spells one option one way (the old spellings still work, unlisted).

use std::process::{Command, Stdio};
use std::time::Duration;

use crate::harness::{run, stampctl_cmd, stampd, Sandbox};

#[test]
fn the_daemon_log_into_a_pipe_has_no_colour_codes() {
    let sb = Sandbox::new("no-colour");
    let config =
        sb.config("stampd.toml", "[device]\nbackend = \"virtual\"\n[loop]\nmax_cycles = 20\n");
    let mut cmd = Command::new(stampd());
    cmd.arg("-c").arg(&config).arg("--no-rt").stdin(Stdio::null());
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

/// A client the daemon's iceoryx2 files do not admit (another user, or no access to the
/// root) is told "permission denied", not iceoryx2's bare "InternalError".
#[test]
fn a_client_without_permission_is_told_so() {
    use std::os::unix::fs::PermissionsExt;
    let sb = Sandbox::new("permission");
    let config = sb.config("stampd.toml", "[device]\nbackend = \"sim\"\n");
    let mut daemon = crate::harness::Daemon::start(&sb, &config);
    // SAFETY: geteuid cannot fail.
    let as_root = unsafe { libc::geteuid() } == 0;
    let mut cmd = if as_root {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"])
            .arg(crate::harness::stampctl());
        c
    } else {
        std::fs::set_permissions(sb.root(), std::fs::Permissions::from_mode(0o000)).unwrap();
        Command::new(crate::harness::stampctl())
    };
    cmd.arg("status").args(sb.connect_args()).args(["--connect-timeout", "0.5"]);
    let out = run(cmd, Duration::from_secs(60));
    if !as_root {
        std::fs::set_permissions(sb.root(), std::fs::Permissions::from_mode(0o750)).unwrap();
    }
    daemon.stop();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("permission denied") && !stderr.contains("InternalError"), "{stderr}");
}

/// The `--help` of `bin args`: it must succeed and have no colour codes in a pipe.
fn help(bin: &std::path::Path, args: &[&str]) -> String {
    let mut cmd = Command::new(bin);
    cmd.args(args).arg("--help");
    let out = run(cmd, Duration::from_secs(60));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{} {args:?} --help failed: {text}", bin.display());
    assert!(!text.contains('\x1b'), "colour codes in a pipe: {text:?}");
    text
}

/// The options a `--help` lists: each option line's names and value, before its text
/// ("-o, --out <DIR>").
fn listed_options(help: &str) -> Vec<&str> {
    help.lines()
        .map(str::trim_start)
        .filter(|l| l.starts_with('-'))
        .map(|l| l.split("  ").next().unwrap_or(l))
        .collect()
}

/// One option name for one thing across stampd, stampctl, stamp-lab and hw-sim: every
/// output location is `-o, --out`, every daemon connection takes `--prefix` with
/// `--ipc-root`, durations are `--duration`, and the old spellings (`--root`, `--seconds`,
/// `--snapshot`, `--max-rate-hz`, `--count`) still parse but are not listed.
#[test]
fn every_binary_spells_one_option_one_way() {
    let (stampd, stampctl) = (stampd(), crate::harness::stampctl());
    let lab = crate::harness::stamp_lab();
    let hw_sim = crate::harness::binaries().join("hw-sim");
    let mut commands: Vec<(&std::path::Path, Vec<&str>)> =
        vec![(&stampd, vec![]), (&stampd, vec!["demo"])];
    for sub in ["pid", "log", "latency", "status", "scope"] {
        commands.push((&stampctl, vec![sub]));
    }
    for sub in [
        "compare",
        "diagnose",
        "add",
        "replay",
        "estimators",
        "steps",
        "calibrate-analog",
        "diagnose-plant",
        "add-plant",
    ] {
        commands.push((&lab, vec![sub]));
    }
    commands.push((&hw_sim, vec!["record"]));
    commands.push((&hw_sim, vec!["show"]));
    for (bin, args) in &commands {
        let text = help(bin, args);
        let what = format!("{} {args:?}", bin.display());
        let options = listed_options(&text);
        assert!(!options.is_empty(), "{what}: no options in {text}");
        for o in &options {
            if o.contains("--out") {
                assert!(o.starts_with("-o, --out"), "{what}: {o}");
            }
            for old in ["--root", "--seconds", "--snapshot", "--max-rate-hz", "--count"] {
                assert!(!o.split([' ', ',']).any(|w| w == old), "{what} lists {o}");
            }
        }
        if options.iter().any(|o| o.starts_with("--prefix")) {
            assert!(options.contains(&"--ipc-root <DIR>"), "{what}: {options:?}");
        }
    }
    // The old spellings parse (an unknown option would fail before --help).
    help(&stampd, &["demo", "--seconds", "1"]);
    help(&stampctl, &["scope", "--snapshot", "x", "--max-rate-hz", "1000"]);
    help(&stampctl, &["status", "--root", "/tmp"]);
}
