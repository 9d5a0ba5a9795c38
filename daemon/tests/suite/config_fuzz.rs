//! Property tests over the configuration reader and the start's checks: generated
//! configurations (every key, values at and beyond their limits, wrong types, long strings),
//! generated simulated-device files, mutated scenario files and arbitrary text. None may
//! panic; every refusal names the file and stays short; every configuration accepted runs
//! a few cycles of the loop on the device it describes.
//!
//! CI runs a fixed number of cases per property (`STAMPD_FUZZ_CASES`, default 128); a
//! longer run is `STAMPD_FUZZ_CASES=20000 cargo test --release -p daemon --test suite config_fuzz`
//! (figures in `docs/fuzzing.md`).

use std::path::{Path, PathBuf};

use daemon::{preflight, Config, LoopSettings, MemoryPublisher, RunError, ServoLoop, VirtualTimer};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, FileFailurePersistence};

/// The longest refusal message allowed, bytes.
const MAX_MESSAGE: usize = 2048;

fn proptest_config() -> ProptestConfig {
    ProptestConfig {
        cases: testkit::fuzz_cases(128),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..ProptestConfig::default()
    }
}

/// Every key of the configuration, as (section, key).
fn keys() -> Vec<(String, String)> {
    let mut full = crate::common::config_with_every_path();
    full.analog.calibration = Some("x".into());
    let table = toml::Table::try_from(&full).unwrap();
    let mut out = Vec::new();
    walk(&table, "", &mut out);
    out
}

fn walk(table: &toml::Table, at: &str, out: &mut Vec<(String, String)>) {
    for (k, v) in table {
        match v {
            toml::Value::Table(t) => {
                let inner = if at.is_empty() { k.clone() } else { format!("{at}.{k}") };
                walk(t, &inner, out);
            }
            _ => out.push((at.to_string(), k.clone())),
        }
    }
}

/// Floats: any, and the edges (NaN, infinities, subnormal, huge).
fn float_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(testkit::toml_float),
        (-1e3f64..1e7).prop_map(testkit::toml_float),
        prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            5e-324,
            1e-300,
            1e300,
            -1.0,
            0.0,
            1e6,
            20e6,
        ])
        .prop_map(testkit::toml_float),
    ]
}

/// Integers: any, small ones and the edges.
fn int_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        (-10i64..100_000).prop_map(|v| v.to_string()),
        prop::sample::select(vec![0i64, -1, 1 << 50, (1 << 50) - 1, i64::MAX, i64::MIN])
            .prop_map(|v| v.to_string()),
    ]
}

/// A value of the same type as the TOML value `like` most of the time, any value otherwise.
///
/// Numbers stay within ±1e4 (and NaN, infinities, 0, negatives): hw-sim does not bound a
/// world's speed, and a plant at 1e9 rad/s makes the simulated device emit billions of
/// transitions in one cycle (the daemon then never finishes its first cycle; noted in
/// docs/fuzzing.md). Everything else about a scenario is fuzzed at full range.
fn value_like(like: &str) -> BoxedStrategy<String> {
    let like = like.trim();
    let small = prop_oneof![
        (-10_000i64..10_000).prop_map(|v| v.to_string()),
        (-1e4f64..1e4).prop_map(testkit::toml_float),
        prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0, 5e-324])
            .prop_map(testkit::toml_float),
    ];
    if like.parse::<f64>().is_ok() || ["nan", "inf"].contains(&like) {
        small.boxed()
    } else {
        prop_oneof![
            1 => Just(like.to_string()),
            1 => "[a-z_]{0,12}".prop_map(|s| format!("{s:?}")),
            1 => any::<bool>().prop_map(|b| b.to_string()),
        ]
        .boxed()
    }
}

/// Values of every type, at and beyond the limits the configuration has.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            0i64,
            -1,
            1,
            2,
            3,
            5,
            6,
            99,
            100,
            255,
            256,
            1023,
            1024,
            4096,
            65_535,
            65_536,
            1 << 32,
            i64::MAX,
            i64::MIN,
        ])
        .prop_map(|v| v.to_string()),
        any::<f64>().prop_map(testkit::toml_float),
        prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            5e-324,
            1e-300,
            1e300,
            -0.0,
            1e6,
            20e6,
            100.0,
            20_000.0,
            0.125,
            0.5,
        ])
        .prop_map(testkit::toml_float),
        any::<bool>().prop_map(|b| b.to_string()),
        "[a-z/._-]{0,24}".prop_map(|s| format!("{s:?}")),
        (0usize..600).prop_map(|n| format!("\"/{}\"", "x".repeat(n))),
        prop::sample::select(vec![
            "\"virtual\"",
            "\"sim\"",
            "\"vendor\"",
            "\"normal\"",
            "\"skip\"",
            "\"delay\"",
            "[0.0, 4095.0]",
            "[2048.0, 2048.0]",
            "[]",
            "{}",
            "\"\"",
        ])
        .prop_map(str::to_string),
    ]
}

/// A configuration document: up to 10 keys, each with a value, grouped by section.
fn document() -> impl Strategy<Value = String> {
    let keys = keys();
    let n = keys.len();
    prop::collection::vec((0..n, value()), 0..10).prop_map(move |entries| {
        let mut sections: Vec<(String, Vec<String>)> = Vec::new();
        for (i, v) in entries {
            let (section, key) = &keys[i];
            let line = format!("{key} = {v}");
            match sections.iter_mut().find(|(s, _)| s == section) {
                Some((_, lines)) => lines.push(line),
                None => sections.push((section.clone(), vec![line])),
            }
        }
        let mut text = String::new();
        for (section, lines) in sections {
            if !section.is_empty() {
                text.push_str(&format!("[{section}]\n"));
            }
            for l in lines {
                text.push_str(&l);
                text.push('\n');
            }
        }
        text
    })
}

/// A refusal: it must name its input and stay short.
fn assert_refusal(message: &str, names: &str) {
    assert!(message.len() <= MAX_MESSAGE, "{} bytes: {message}", message.len());
    assert!(message.contains(names), "{names:?} not in {message}");
}

/// The start's checks, then a few cycles on the device, as the start runs them.
fn check_and_run(config: &mut Config, dir: &Path) {
    // A run that stops, under its own services, on a private recording directory.
    config.servo.max_cycles = 5;
    config.ipc.root = dir.join("iox").display().to_string();
    if config.record.dir.is_some() {
        config.record.dir = Some(dir.join("rec"));
    }
    if config.validate("after").is_err() {
        return;
    }
    match preflight(config) {
        Err(e) => {
            if std::env::var_os("STAMPD_FUZZ_VERBOSE").is_some() {
                eprintln!("refused: {e}");
            }
            assert_short(&e)
        }
        Ok(prepared) => {
            let device = match prepared.device.open() {
                Ok(d) => d,
                Err(e) => return assert_short(&e),
            };
            let settings = LoopSettings::from_config(config);
            let servo =
                ServoLoop::new(settings, device, MemoryPublisher::new(8), VirtualTimer::new());
            let Ok(mut servo) = servo else { return };
            if let Some(model) = prepared.model {
                let Ok(with) = servo.with_model(model) else {
                    return;
                };
                servo = with;
            }
            if let Some(analog) = prepared.analog {
                servo = servo.with_analog(analog);
            }
            for _ in 0..5 {
                servo.run_cycle();
            }
            if std::env::var_os("STAMPD_FUZZ_VERBOSE").is_some() {
                eprintln!(
                    "ran: {:?}",
                    config.device.sim_device.as_ref().or(config.device.scenario.as_ref())
                );
            }
            let _ = servo.safe_stop();
        }
    }
}

/// The error as the binary prints it, with its sources, stays short.
fn assert_short(e: &RunError) {
    let m = testkit::error_chain(e);
    assert!(m.len() <= MAX_MESSAGE, "{} bytes: {m}", m.len());
}

proptest! {
    #![proptest_config(proptest_config())]

    /// Arbitrary text: refused with the file's name, or accepted; never a panic.
    #[test]
    fn arbitrary_text_is_refused_with_the_files_name(text in any::<String>()) {
        if let Err(e) = Config::parse(&text, "fuzz.toml") {
            assert_refusal(&e.to_string(), "fuzz.toml");
        }
    }

    /// Generated configurations: refused with the file and the key, or checked and run.
    #[test]
    fn generated_configurations_are_refused_or_run(text in document()) {
        let dir = tempfile::tempdir().unwrap();
        match Config::parse(&text, "fuzz.toml") {
            Err(e) => assert_refusal(&e.to_string(), "fuzz.toml"),
            Ok(mut config) => {
                if config.device.backend == daemon::Backend::Sim {
                    config.device.backend = daemon::Backend::Virtual;
                }
                check_and_run(&mut config, dir.path());
            }
        }
    }

    /// Generated simulated-device files (`device.sim_device`): sizes, clocks, faults.
    #[test]
    fn generated_device_files_are_refused_or_run(
        tap in prop_oneof![Just(0u64), 0u64..2_000_000, Just(1_000_000_000_000), Just(i64::MAX as u64)],
        clock in float_value(),
        drift in float_value(),
        start_tick in int_value(),
        fault_start in float_value(),
        fault_len in float_value(),
        fault in prop::sample::select(vec![
            "\"read_failure\"",
            "\"disconnect\"",
            "{ glitch = { channel = 0, jump = 3, stamped = true } }",
            "{ glitch = { channel = 7, jump = -9223372036854775808, stamped = false } }",
            "{ stuck_register = { addr = 0 } }",
            "{ stuck_register = { addr = 65535 } }",
            "\"melt\"",
        ]),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let device = dir.path().join("device.toml");
        let text = format!(
            "tap_capacity = {tap}\nclock_hz = {clock}\ndrift_ppm = {drift}\nstart_tick = {start_tick}\n\
             [[faults]]\nwhen = {{ time = {{ start_s = {fault_start}, duration_s = {fault_len} }} }}\nfault = {fault}\n"
        );
        std::fs::write(&device, text).unwrap();
        let mut config = Config::parse("[device]\nbackend = \"virtual\"\n", "fuzz.toml").unwrap();
        config.device.sim_device = Some(device);
        check_and_run(&mut config, dir.path());
    }

    /// A shipped scenario with one value replaced by a generated one (mostly of its type).
    #[test]
    fn mutated_scenarios_are_refused_or_run((path, mutated) in mutated_scenario()) {
        let dir = tempfile::tempdir().unwrap();
        let scenario = dir.path().join(path.file_name().unwrap());
        std::fs::write(&scenario, mutated).unwrap();
        let mut config = Config::parse("[device]\nbackend = \"virtual\"\n", "fuzz.toml").unwrap();
        config.device.scenario = Some(scenario);
        check_and_run(&mut config, dir.path());
    }
}

/// A shipped scenario and its text with one `key = value` line's value replaced.
fn mutated_scenario() -> impl Strategy<Value = (PathBuf, String)> {
    let files = scenario_files();
    prop::sample::select(files).prop_flat_map(|path| {
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let assignments: Vec<usize> = (0..lines.len())
            .filter(|&i| !lines[i].trim_start().starts_with('#') && lines[i].contains(" = "))
            .collect();
        prop::sample::select(assignments).prop_flat_map(move |at| {
            let (key, old) = lines[at].split_once(" = ").unwrap_or_default();
            let (key, old) = (key.to_string(), old.to_string());
            let (path, lines) = (path.clone(), lines.clone());
            value_like(&old).prop_map(move |v| {
                let mut mutated = lines.clone();
                mutated[at] = format!("{key} = {v}");
                if std::env::var_os("STAMPD_FUZZ_VERBOSE").is_some() {
                    eprintln!("scenario {}: {}", path.display(), mutated[at]);
                }
                (path.clone(), mutated.join("\n"))
            })
        })
    })
}

fn scenario_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}
