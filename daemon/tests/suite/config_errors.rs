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
    assert_eq!(invalid_key("[estimator]\nstamps = 33\norder = 1\n"), "estimator.stamps");
    assert_eq!(invalid_key("[estimator]\norder = 9\nstamps = 5\n"), "estimator.order");
}

#[test]
fn rate_must_be_in_range() {
    let e = err("[loop]\nrate_hz = 50.0\n");
    assert!(e.contains("loop.rate_hz") && e.contains("out of range"), "{e}");
    assert_eq!(invalid_key("[loop]\nrate_hz = 20001.0\n"), "loop.rate_hz");
    assert!(Config::parse("[loop]\nrate_hz = 20000.0\n", "t").is_ok());
    assert!(Config::parse("[loop]\nrate_hz = 100.0\n", "t").is_ok());
    assert_eq!(invalid_key("[loop]\nrate_hz = 1000.0\nspin_us = 1000\n"), "loop.spin_us");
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
    assert_eq!(invalid_key("[device]\nbackend = \"vendor\"\n"), "device.vendor.library");
    assert_eq!(invalid_key("[loop]\nsync = true\n"), "loop.sync");
    assert_eq!(invalid_key("[channels]\nreference = 1\n"), "channels.reference");
    assert_eq!(invalid_key("[channels]\nestimate = 3\n"), "channels.estimate");
    assert_eq!(invalid_key("[output]\nlimit_volts = 12.0\n"), "output.limit_volts");
    assert_eq!(invalid_key("[output]\nwatchdog_cycles = 0\n"), "output.watchdog_cycles");
    assert_eq!(invalid_key("[realtime]\npriority = 0\n"), "realtime.priority");
    assert_eq!(invalid_key("[ipc]\nprefix = \"a/\"\n"), "ipc.prefix");
    assert_eq!(
        invalid_key("[device]\nreconnect_initial_cycles = 10\nreconnect_max_cycles = 5\n"),
        "device.reconnect_max_cycles"
    );
}

#[test]
fn a_missing_file_is_named() {
    let e = Config::load(std::path::Path::new("/nonexistent/stampd.toml")).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/stampd.toml") && e.contains("cannot read"), "{e}");
}

fn deploy_toml() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../deploy/stampd.toml")
}

/// The shipped file holds the defaults, but for the iceoryx2 root the unit's
/// `deploy/stampd.tmpfiles` makes (its /tmp is private).
#[test]
fn the_shipped_config_is_valid_and_holds_the_defaults() {
    let mut c = Config::load(&deploy_toml()).unwrap();
    assert_eq!(c.ipc.root, "/run/stampd/iceoryx2");
    c.ipc.root = String::new();
    assert_eq!(c, Config::default());
}

/// Every key of the configuration appears in the shipped file, with a comment above it.
#[test]
fn the_shipped_config_documents_every_key() {
    let text = std::fs::read_to_string(deploy_toml()).unwrap();
    let full = crate::common::config_with_every_path();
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

// --- `--check-config` is the gate: the check and the start refuse alike -----------------

const STAMPD: &str = env!("CARGO_BIN_EXE_stampd");

/// hw-sim-ffi's `libhw_sim.so`, built with the tests (a dev-dependency).
fn hw_sim_library() -> PathBuf {
    testkit::beside_test_binary("libhw_sim.so")
}

/// A configuration that runs 20 virtual cycles under its own services, plus `extra`.
fn config_file(dir: &std::path::Path, name: &str, extra: &str) -> PathBuf {
    let base = format!(
        "[loop]\nmax_cycles = 20\n[ipc]\nprefix = \"stampd-test/{}-{name}\"\nroot = \"{}\"\n",
        std::process::id(),
        dir.join("iox").display()
    );
    // `extra` may reopen [loop] or [ipc]: put its sections first, then the base's missing ones.
    let text = merge(&base, extra);
    let path = dir.join(format!("config-{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `extra` over `base`, both small TOML documents (tables of tables), as TOML text.
fn merge(base: &str, extra: &str) -> String {
    let mut table: toml::Table = toml::from_str(base).unwrap();
    let Ok(over) = toml::from_str::<toml::Table>(extra) else {
        // Not TOML on purpose: appended as is.
        return format!("{}\n{extra}", toml::to_string(&table).unwrap());
    };
    for (k, v) in over {
        match (table.get_mut(&k), v) {
            (Some(toml::Value::Table(t)), toml::Value::Table(o)) => t.extend(o),
            (_, v) => {
                table.insert(k, v);
            }
        }
    }
    toml::to_string(&table).unwrap()
}

/// The binary's error: `stderr` from its last line that starts with `stampd: `.
fn error_line(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    assert!(!text.contains("panicked"), "{text}");
    let at = text
        .rfind("\nstampd: ")
        .map(|i| i + 1)
        .or_else(|| text.starts_with("stampd: ").then_some(0))
        .unwrap_or_else(|| panic!("no error line in:\n{text}"));
    text[at..].trim_end().to_string()
}

/// `path` passes the check, and the start runs it to its end (`loop.max_cycles`, 20 in
/// these files).
fn check_and_run(path: &std::path::Path) {
    let check =
        std::process::Command::new(STAMPD).arg("--check-config").arg(path).output().unwrap();
    assert!(check.status.success(), "{}", error_line(&check.stderr));
    let start = std::process::Command::new(STAMPD).arg("--config").arg(path).output().unwrap();
    let stdout = String::from_utf8_lossy(&start.stdout);
    assert!(stdout.contains("stopped after 20 cycles"), "{stdout}");
}

/// Runs `--check-config` and the start on `path`; both must refuse, with one message.
fn check_and_start(path: &std::path::Path) -> String {
    let check =
        std::process::Command::new(STAMPD).arg("--check-config").arg(path).output().unwrap();
    assert_eq!(check.status.code(), Some(2), "{}", error_line(&check.stderr));
    let start = std::process::Command::new(STAMPD)
        .arg("--config")
        .arg(path)
        .env_remove("NOTIFY_SOCKET")
        .output()
        .unwrap();
    assert!(!start.status.success(), "the start accepted {path:?}");
    let (c, s) = (error_line(&check.stderr), error_line(&start.stderr));
    assert_eq!(c, s, "check and start disagree on {path:?}");
    assert!(c.len() < 700, "{} bytes: {c}", c.len());
    c
}

#[test]
fn the_base_of_the_refused_configurations_runs() {
    let dir = tempfile::tempdir().unwrap();
    let path = config_file(dir.path(), "base", "[device]\nbackend = \"virtual\"\n");
    check_and_run(&path);
}

/// Every configuration of issue 11 the start refused and the check passed, and the ones that
/// crashed the daemon: refused by both, with the same message naming the key (and the file).
#[test]
fn every_configuration_the_start_refuses_the_check_refuses_with_the_same_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let bad_scenario = write("bad-scenario.toml", "[plant\nkind = 1\n");
    let bad_device = write("bad-device.toml", "clock_hz = \"fast\"\n");
    let bad_fault = write(
        "bad-fault.toml",
        "[[faults]]\nwhen = { time = { start_s = -1.0, duration_s = 1.0 } }\nfault = \"read_failure\"\n",
    );
    let tap_1e12 = write("tap-1e12.toml", "tap_capacity = 1000000000000\n");
    let tap_max = write("tap-max.toml", &format!("tap_capacity = {}\n", i64::MAX));
    let drift = write("drift.toml", "drift_ppm = 1e300\n");
    let not_a_library = write("not-a-library.so", "this is text\n");
    let recording = d.join("old-recording");
    std::fs::create_dir(&recording).unwrap();
    std::fs::write(recording.join("meta.toml"), "").unwrap();
    let lib = hw_sim_library();
    let long_root = format!("/tmp/{}", "r".repeat(200));
    let huge_value = format!("[loop]\nrate_hz = \"{}\"\n", "x".repeat(1 << 19));
    let cases: Vec<(&str, String, &str)> = vec![
        ("missing-scenario", "[device]\nbackend = \"virtual\"\nscenario = \"/nonexistent/s.toml\"\n".into(), "device.scenario"),
        ("malformed-scenario", format!("[device]\nbackend = \"virtual\"\nscenario = \"{bad_scenario}\"\n"), "device.scenario"),
        ("missing-sim-device", "[device]\nsim_device = \"/nonexistent/d.toml\"\n".into(), "device.sim_device"),
        ("malformed-sim-device", format!("[device]\nsim_device = \"{bad_device}\"\n"), "device.sim_device"),
        ("bad-fault", format!("[device]\nsim_device = \"{bad_fault}\"\n"), "fault 0"),
        ("missing-library", "[device]\nbackend = \"vendor\"\nvendor.library = \"/nonexistent/libtd.so\"\n".into(), "device.vendor.library"),
        ("not-a-library", format!("[device]\nbackend = \"vendor\"\nvendor.library = \"{not_a_library}\"\n"), "device.vendor.library"),
        ("missing-symbol", format!("[device]\nbackend = \"vendor\"\nvendor.library = \"{}\"\nvendor.symbols.get_long = \"tdNope\"\n", lib.display()), "device.vendor.symbols.get_long"),
        ("relative-root", "[ipc]\nroot = \"relative/iox\"\n".into(), "ipc.root"),
        ("long-root", format!("[ipc]\nroot = \"{long_root}\"\n"), "ipc.root"),
        ("long-prefix", format!("[ipc]\nprefix = \"{}\"\n", "p".repeat(300)), "ipc.prefix"),
        ("cpu-4096", "[realtime]\ncpu = 4096\n".into(), "realtime.cpu"),
        ("cpu-1000", "[realtime]\ncpu = 1000\n".into(), "realtime.cpu"),
        ("relay-cpu-4096", "[realtime]\nrelay_cpu = 4096\n".into(), "realtime.relay_cpu"),
        ("relay-cpu-1000", "[realtime]\nrelay_cpu = 1000\n".into(), "realtime.relay_cpu"),
        ("tap-1e12", format!("[device]\nsim_device = \"{tap_1e12}\"\n"), "tap_capacity"),
        ("tap-i64-max", format!("[device]\nsim_device = \"{tap_max}\"\n"), "tap_capacity"),
        ("drift-1e300", format!("[device]\nsim_device = \"{drift}\"\n"), "drift_ppm"),
        ("huge-stack", "[realtime]\nprefault_stack_kib = 4000000000\n".into(), "realtime.prefault_stack_kib"),
        ("clock-1e300", "[estimator]\nclock_hz = 1e300\n".into(), "estimator.clock_hz"),
        ("recording-exists", format!("[record]\ndir = \"{}\"\n", recording.display()), "record.dir"),
        ("record-dir-exists", format!("[record]\ndir = \"{}\"\n", d.display()), "record.dir"),
        ("record-dir-under-a-file", format!("[record]\ndir = \"{not_a_library}/rec\"\n"), "record.dir"),
        ("missing-model", "[model]\npath = \"/nonexistent/m.toml\"\n".into(), "model.path"),
        ("huge-line", huge_value, "rate_hz"),
    ];
    for (name, extra, key) in cases {
        let path = config_file(d, name, &extra);
        let message = check_and_start(&path);
        eprintln!("{name}: {message}");
        assert!(message.contains(key), "{name}: {message}");
    }
}

/// A scenario whose world would make a cycle generate an unbounded number of transitions
/// (issue 11: `plant.profile.velocity = 1e9` passed the check and hung the first cycle) is
/// refused by both, naming the key; one within the bound runs.
#[test]
fn a_world_too_fast_for_a_cycle_is_refused_by_check_and_start_alike() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenario = |name: &str, plant: &str| {
        let p = d.join(format!("{name}.toml"));
        let text = format!(
            "servo_hz = 1000.0\nduration = 1.0\n{plant}\n[encoders.ch1]\nlines = 100\nmount = \"motor\"\n"
        );
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let profile = |body: &str| format!("[plant]\nkind = \"profile\"\n[plant.profile]\n{body}");
    let motor = "[plant]\nkind = \"dynamics\"\ninitial_velocity = 1e9\n[plant.motor]\namplifier_gain = 2.0\ntorque_constant = 0.05\ninertia = 1e-5\n";
    let cases = [
        ("velocity-1e9", profile("velocity = 1e9\n"), "plant.profile.velocity"),
        // 1.3e6 transitions a second: within the counter's rate, 1273 per 1 kHz cycle.
        ("velocity-per-cycle", profile("velocity = 2e4\n"), "plant.profile.velocity"),
        (
            "sine-1e6",
            profile("[[plant.profile.sine]]\namplitude = 1e6\nfrequency = 1.0\n"),
            "plant.profile.sine.0",
        ),
        ("ramp-1e6", profile("acceleration = 1e6\n"), "plant.profile.acceleration"),
        (
            "step-1e-12",
            "[plant]\nkind = \"profile\"\nstep = 1e-12\n[plant.profile]\nvelocity = 1.0\n"
                .to_string(),
            "plant.step",
        ),
        ("initial-velocity-1e9", motor.to_string(), "plant.initial_velocity"),
    ];
    for (name, plant, key) in cases {
        let s = scenario(name, &plant);
        let path =
            config_file(d, name, &format!("[device]\nbackend = \"virtual\"\nscenario = \"{s}\"\n"));
        let message = check_and_start(&path);
        eprintln!("{name}: {message}");
        assert!(message.contains(key), "{name}: {message}");
        assert!(message.contains(&s), "{name} names the file: {message}");
    }
    // Just within the per-cycle bound (1018 a cycle) it runs.
    let s = scenario("within", &profile("velocity = 1.6e4\n"));
    let path =
        config_file(d, "within", &format!("[device]\nbackend = \"virtual\"\nscenario = \"{s}\"\n"));
    check_and_run(&path);
}

/// A configuration file far larger than any configuration is refused without reading it.
#[test]
fn an_oversized_configuration_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    let mut text = String::from("# ");
    text.push_str(&"x".repeat(2 << 20));
    std::fs::write(&path, text).unwrap();
    let message = check_and_start(&path);
    assert!(message.contains("larger than"), "{message}");
}
