//! Configuration errors name the key and the reason; the shipped `deploy/stampd.toml`
//! documents every key with its default.

use std::path::PathBuf;

use daemon::{Config, ConfigError};

fn err(text: &str) -> String {
    match Config::parse(text, "test.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn invalid_key(text: &str) -> &'static str {
    match Config::parse(text, "test.toml") {
        Err(ConfigError::Invalid { key, .. }) => key,
        other => panic!("expected an invalid value, got {other:?}"),
    }
}

#[test]
fn order_needs_enough_stamps() {
    let e = err("[estimator]\norder = 3\nstamps = 3\n");
    assert!(e.contains("estimator.stamps"), "{e}");
    assert!(e.contains("order 3 needs at least 4 stamps"), "{e}");
    assert!(e.starts_with("test.toml: "), "{e}");
    assert_eq!(
        invalid_key("[estimator]\nstamps = 17\norder = 1\n"),
        "estimator.stamps"
    );
    assert_eq!(
        invalid_key("[estimator]\norder = 9\nstamps = 5\n"),
        "estimator.order"
    );
}

#[test]
fn rate_must_be_in_range() {
    let e = err("[loop]\nrate_hz = 50.0\n");
    assert!(
        e.contains("loop.rate_hz") && e.contains("out of range"),
        "{e}"
    );
    assert_eq!(invalid_key("[loop]\nrate_hz = 20001.0\n"), "loop.rate_hz");
    assert!(Config::parse("[loop]\nrate_hz = 20000.0\n", "t").is_ok());
    assert!(Config::parse("[loop]\nrate_hz = 100.0\n", "t").is_ok());
    assert_eq!(
        invalid_key("[loop]\nrate_hz = 1000.0\nspin_us = 1000\n"),
        "loop.spin_us"
    );
}

#[test]
fn unknown_backends_and_keys_are_named() {
    let e = err("[device]\nbackend = \"usb\"\n");
    assert!(e.contains("usb") && e.contains("backend"), "{e}");
    let e = err("[loop]\nrate = 1000.0\n");
    assert!(e.contains("unknown field") && e.contains("rate"), "{e}");
    let e = err("[loops]\n");
    assert!(e.contains("loops"), "{e}");
}

#[test]
fn inconsistent_settings_are_refused() {
    assert_eq!(
        invalid_key("[device]\nbackend = \"vendor\"\n"),
        "device.vendor.library"
    );
    assert_eq!(invalid_key("[loop]\nsync = true\n"), "loop.sync");
    assert_eq!(
        invalid_key("[channels]\nreference = 1\n"),
        "channels.reference"
    );
    assert_eq!(
        invalid_key("[channels]\nestimate = 3\n"),
        "channels.estimate"
    );
    assert_eq!(
        invalid_key("[output]\nlimit_volts = 12.0\n"),
        "output.limit_volts"
    );
    assert_eq!(
        invalid_key("[output]\nwatchdog_cycles = 0\n"),
        "output.watchdog_cycles"
    );
    assert_eq!(
        invalid_key("[realtime]\npriority = 0\n"),
        "realtime.priority"
    );
    assert_eq!(invalid_key("[ipc]\nprefix = \"a/\"\n"), "ipc.prefix");
    assert_eq!(
        invalid_key("[device]\nreconnect_initial_cycles = 10\nreconnect_max_cycles = 5\n"),
        "device.reconnect_max_cycles"
    );
}

#[test]
fn a_missing_file_is_named() {
    let e = Config::load(std::path::Path::new("/nonexistent/stampd.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/nonexistent/stampd.toml") && e.contains("cannot read"),
        "{e}"
    );
}

fn deploy_toml() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../deploy/stampd.toml")
}

#[test]
fn the_shipped_config_is_valid_and_holds_the_defaults() {
    let c = Config::load(&deploy_toml()).unwrap();
    assert_eq!(c, Config::default());
}

/// Every key of the configuration appears in the shipped file, with a comment above it.
#[test]
fn the_shipped_config_documents_every_key() {
    let text = std::fs::read_to_string(deploy_toml()).unwrap();
    let mut full = Config::default();
    full.device.scenario = Some("x".into());
    full.device.sim_device = Some("x".into());
    full.device.vendor.library = Some("x".into());
    full.model.path = Some("x".into());
    full.record.dir = Some("x".into());
    let table = toml::Table::try_from(&full).unwrap();
    let mut missing = Vec::new();
    walk(&table, &mut |key| {
        let lines: Vec<&str> = text.lines().collect();
        let documented = lines.iter().enumerate().any(|(i, line)| {
            let l = line.trim_start_matches('#').trim_start();
            l.starts_with(&format!("{key} =")) && comment_above(&lines, i)
        });
        if !documented {
            missing.push(key.to_string());
        }
    });
    assert!(missing.is_empty(), "undocumented keys: {missing:?}");
}

/// A comment precedes line `i`, with only other `key = value` lines between.
fn comment_above(lines: &[&str], i: usize) -> bool {
    lines[..i]
        .iter()
        .rev()
        .find(|l| !l.contains(" = ") || l.starts_with('#'))
        .is_some_and(|l| l.starts_with('#'))
}

fn walk(table: &toml::Table, f: &mut dyn FnMut(&str)) {
    for (k, v) in table {
        match v {
            toml::Value::Table(t) => walk(t, f),
            _ => f(k),
        }
    }
}
