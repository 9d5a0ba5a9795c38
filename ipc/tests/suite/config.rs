//! The iceoryx2 configuration is built in code: opening the daemon's and a client's ports
//! never looks for an iceoryx2 config file, so its "No config file was loaded" warning never
//! appears (checked in a child process, whose stderr is captured; a control run that asks
//! iceoryx2 for its global config shows the warning does appear when a file is looked up).

use crate::common;

use std::process::Command as Process;
use std::time::Duration;

use common::{estimate, isolated, within};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig};

const MODE: &str = "STAMPD_IPC_TEST_CONFIG_MODE";
const PREFIX: &str = "STAMPD_IPC_TEST_PREFIX";
const ROOT: &str = "STAMPD_IPC_TEST_ROOT";
const WARNING: &str = "No config file was loaded";

/// Child body of [`no_config_file_warning`]: mode `ours` opens our ports, mode `global`
/// asks iceoryx2 for its global config (the control).
#[test]
#[ignore = "child process of no_config_file_warning"]
fn child_opens_ports() {
    let Ok(mode) = std::env::var(MODE) else {
        return;
    };
    let mut config = IpcConfig::with_prefix(&std::env::var(PREFIX).unwrap());
    config.root = Some(std::env::var(ROOT).unwrap().into());
    if mode == "global" {
        let _ = iceoryx2::config::Config::global_config();
        return;
    }
    let mut daemon = DaemonPorts::new(&config).unwrap();
    let mut client = ClientPorts::open(&config, ClientRole::default()).unwrap();
    daemon.publish_estimate(&estimate(3)).unwrap();
    common::relayed(&daemon, 1);
    assert_eq!(client.receive_estimate().unwrap(), Some(estimate(3)));
}

fn run_child(mode: &str, config: &IpcConfig, root: &std::path::Path) -> String {
    // The child runs in an empty directory, so no project-local iceoryx2 config is found.
    let cwd = tempfile::tempdir().unwrap();
    let out = Process::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "config::child_opens_ports", "--nocapture"])
        .current_dir(cwd.path())
        .env(MODE, mode)
        .env(PREFIX, &config.prefix)
        .env(ROOT, root)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "child {mode} failed:\n{stdout}\n{stderr}");
    stdout + &stderr
}

#[test]
fn no_config_file_warning() {
    within(Duration::from_secs(60), || {
        let (config, root) = isolated("cfg");
        let ours = run_child("ours", &config, root.path());
        assert!(!ours.contains(WARNING), "our ports looked up a config file:\n{ours}");
        assert!(ours.contains("1 passed"), "the child ran its body:\n{ours}");
        // The control proves the child's stderr would carry the warning if a lookup
        // happened; without it the negative check above could pass vacuously (e.g. if the
        // log were not captured, or the warning's text changed).
        let control = run_child("global", &config, root.path());
        assert!(
            control.contains(WARNING),
            "control run: iceoryx2's lookup did not print {WARNING:?} (is an iceoryx2 config \
             file installed in the user's config dir or /etc/iceoryx2? then this check cannot \
             be made here):\n{control}"
        );
    });
}
