//! The Python clients (`examples/python`): their ctypes structures against shm-schema's
//! layout, the subscriber and the controller against the real daemon, and the recording
//! loader against the recording crate's reader. They need iceoryx2's Python package at our
//! version and pandas (`examples/python/requirements.txt`): `.ci/run` installs them in a venv
//! and names its interpreter in `STAMPD_PYTHON`; without it, `python3` must have them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Output};
use std::time::Duration;

use crate::harness::{run, Daemon, Sandbox};
use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta, Recording, RecordingWriter,
    SourceKind,
};

fn examples() -> PathBuf {
    crate::harness::client_lib_dir().join("examples/python")
}

fn python() -> Process {
    let exe = std::env::var_os("STAMPD_PYTHON").unwrap_or_else(|| "python3".into());
    let mut cmd = Process::new(&exe);
    cmd.env("PYTHONPATH", examples()).env("PYTHONDONTWRITEBYTECODE", "1");
    cmd
}

/// Whether the Python packages are there. Under CI (`CI=true`, where `.ci/run` installs
/// them) their absence fails the test; elsewhere the test says it is skipped and why.
fn python_ready() -> bool {
    let mut cmd = python();
    cmd.args(["-c", "import iceoryx2, pandas"]);
    let ok = run_quiet(cmd);
    assert!(
        ok || std::env::var("CI").as_deref() != Ok("true"),
        "the Python packages are required under CI (STAMPD_PYTHON, requirements.txt)"
    );
    if !ok {
        eprintln!(
            "skipped: no iceoryx2/pandas for {:?} (set STAMPD_PYTHON to a venv with \
             client-lib/examples/python/requirements.txt)",
            std::env::var_os("STAMPD_PYTHON").unwrap_or_else(|| "python3".into())
        );
    }
    ok
}

fn run_quiet(mut cmd: Process) -> bool {
    cmd.stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Runs `python ARGS` and returns its stdout, failing with both streams otherwise.
fn run_python(args: &[&str], timeout: Duration) -> String {
    let mut cmd = python();
    cmd.args(args);
    let out: Output = run(cmd, timeout);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "python {args:?} failed ({}); is iceoryx2 installed for it (STAMPD_PYTHON, \
         requirements.txt)?\nstdout: {stdout}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The flags (lower-case names) and constants the Python module repeats.
fn rust_constants(out: &mut BTreeMap<String, String>) {
    for (bit, name) in shm_schema::FLAG_NAMES {
        out.insert(format!("flag.{}", name.to_lowercase()), bit.to_string());
    }
    let constants = [
        ("COMMAND_ENABLE", shm_schema::COMMAND_ENABLE.to_string()),
        ("COMMAND_ZERO", shm_schema::COMMAND_ZERO.to_string()),
        ("NO_CYCLE", shm_schema::NO_CYCLE.to_string()),
        ("EVENT_NEW_ESTIMATE", shm_schema::EVENT_NEW_ESTIMATE.to_string()),
        ("DEFAULT_PREFIX", shm_schema::DEFAULT_PREFIX.to_string()),
        ("RECORD_OFF", shm_schema::RECORD_OFF.to_string()),
        ("RECORD_ACTIVE", shm_schema::RECORD_ACTIVE.to_string()),
        ("RECORD_STOPPED", shm_schema::RECORD_STOPPED.to_string()),
    ];
    for (key, value) in constants {
        out.insert(format!("const.{key}"), value);
    }
}

/// [`shm_schema::layouts`] as the `Type.key value` lines the Python side prints, with the
/// constants.
fn rust_layout() -> BTreeMap<String, String> {
    let mut r = BTreeMap::new();
    for t in shm_schema::layouts() {
        let name = t.name;
        r.insert(format!("{name}.size"), t.size.to_string());
        r.insert(format!("{name}.align"), t.align.to_string());
        r.insert(format!("{name}.type_name"), t.type_name.to_string());
        let fields: Vec<&str> = t.fields.iter().map(|f| f.name).collect();
        r.insert(format!("{name}.fields"), fields.join(","));
        for f in &t.fields {
            r.insert(format!("{name}.{}.offset", f.name), f.offset.to_string());
            r.insert(format!("{name}.{}.size", f.name), f.size.to_string());
        }
    }
    rust_constants(&mut r);
    r
}

const PYTHON_LAYOUT: &str = r#"
import ctypes, stampd
for t in stampd.TYPES:
    n = t.__name__
    print(f"{n}.size {ctypes.sizeof(t)}")
    print(f"{n}.align {ctypes.alignment(t)}")
    print(f"{n}.type_name {t.type_name()}")
    print(f"{n}.fields {','.join(f for f, _ in t._fields_)}")
    for f, _ in t._fields_:
        d = getattr(t, f)
        print(f"{n}.{f}.offset {d.offset}")
        print(f"{n}.{f}.size {d.size}")
for name, bit in stampd.FLAGS.items():
    print(f"flag.{name} {bit}")
for k in ["COMMAND_ENABLE", "COMMAND_ZERO", "NO_CYCLE", "EVENT_NEW_ESTIMATE", "DEFAULT_PREFIX",
          "RECORD_OFF", "RECORD_ACTIVE", "RECORD_STOPPED"]:
    print(f"const.{k} {getattr(stampd, k)}")
"#;

#[test]
fn the_ctypes_structures_and_flags_match_shm_schema() {
    if !python_ready() {
        return;
    }
    let out = run_python(&["-c", PYTHON_LAYOUT], Duration::from_secs(60));
    let python: BTreeMap<String, String> = out
        .lines()
        .map(|l| {
            let (k, v) = l.split_once(' ').unwrap();
            (k.to_string(), v.to_string())
        })
        .collect();
    let rust = rust_layout();
    for (key, value) in &rust {
        assert_eq!(python.get(key), Some(value), "{key}: Python against Rust");
    }
    assert_eq!(python.len(), rust.len(), "Python has other types or fields");
}

#[test]
fn the_requirements_pin_the_iceoryx2_of_cargo_lock() {
    let lock = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.lock"))
        .unwrap();
    let version = lock
        .split("[[package]]")
        .find(|p| p.contains("\nname = \"iceoryx2\"\n"))
        .and_then(|p| p.lines().find_map(|l| l.strip_prefix("version = ")))
        .unwrap()
        .trim_matches('"');
    let requirements = std::fs::read_to_string(examples().join("requirements.txt")).unwrap();
    assert!(
        requirements.lines().any(|l| l == format!("iceoryx2=={version}")),
        "requirements.txt does not pin iceoryx2=={version}"
    );
}

/// The simulated motor on a virtual clock, in lockstep with the controller.
fn motor_config(sb: &Sandbox) -> PathBuf {
    sb.lockstep_motor_config(500, "stats_every = 100\n")
}

fn field(stdout: &str, name: &str) -> f64 {
    let rest = stdout
        .split(&format!("{name}="))
        .nth(1)
        .unwrap_or_else(|| panic!("no {name}= in {stdout}"));
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn the_python_controller_holds_a_step_on_the_simulated_motor() {
    if !python_ready() {
        return;
    }
    let sb = Sandbox::new("py-pid");
    let _d = Daemon::start(&sb, &motor_config(&sb));
    let root = sb.root().display().to_string();
    let script = examples().join("controller.py").display().to_string();
    let stdout = run_python(
        &[&script, "--prefix", &sb.prefix, "--root", &root, "--step", "100", "--cycles", "1500"],
        Duration::from_secs(180),
    );
    // As the C example: the last quarter within 2 counts, mean within 0.5 counts.
    assert!(field(&stdout, "max_error") < 2.0, "{stdout}");
    assert!(field(&stdout, "mean_error").abs() < 0.5, "{stdout}");
    assert_eq!(field(&stdout, "cycles"), 1500.0, "{stdout}");
}

#[test]
fn the_python_subscriber_receives_every_estimate_in_order() {
    if !python_ready() {
        return;
    }
    let sb = Sandbox::new("py-sub");
    // Real time (the "sim" backend) at 200 Hz: the 16 estimates a subscriber buffers are
    // 80 ms of slack for a loaded machine.
    let config = sb.config(
        "stampd.toml",
        "[device]\nbackend = \"sim\"\n[loop]\nrate_hz = 200.0\nstats_every = 100\n\
         [units]\nname = \"deg\"\nper_count = 0.9\n",
    );
    let _d = Daemon::start(&sb, &config);
    let root = sb.root().display().to_string();
    let script = examples().join("subscriber.py").display().to_string();
    let stdout = run_python(
        &[&script, "--prefix", &sb.prefix, "--root", &root, "--count", "400", "--every", "100"],
        Duration::from_secs(120),
    );
    assert!(stdout.contains("received=400 gaps=0"), "{stdout}");
    // Shown in the daemon's units.
    assert_eq!(stdout.matches(" deg  velocity ").count(), 4, "{stdout}");
}

#[test]
fn a_python_client_without_a_daemon_says_so() {
    if !python_ready() {
        return;
    }
    let sb = Sandbox::new("py-none");
    let root = sb.root().display().to_string();
    let script = examples().join("subscriber.py").display().to_string();
    let mut cmd = python();
    cmd.args([&script, "--prefix", &sb.prefix, "--root", &root]);
    let out = run(cmd, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&format!("subscriber: no stampd serves {}", sb.prefix)), "{err}");
}

/// A recording with reversals on both channels, flags and a missing command.
fn write_recording(dir: &Path) -> Recording {
    let mut meta = Meta::new(
        20e6,
        1000.0,
        Channel1Meta { counts_per_rev: 400, skip: 0 },
        SourceKind::External,
    );
    meta.ch2 = Some(Channel2Meta { counts_per_rev: 20000, all_edges: true });
    let mut w = RecordingWriter::create(dir, &meta, CycleColumns::ALL).unwrap();
    let (mut c1, mut c2) = (0i64, 0i64);
    // A deterministic walk: up, down, and turns on both channels, and one loss on channel 1.
    for k in 0..200u64 {
        let gap = k == 120;
        c1 += if gap { 7 } else { [1, 1, -1, 1, -1, -1, 1, 1][(k % 8) as usize] };
        w.write_edge(EdgeRow { t: 1_000 + 20_000 * k, ch: 1, count: c1, gap }).unwrap();
        c2 += [1, -1, -1, 1, 1][(k % 5) as usize];
        w.write_edge(EdgeRow { t: 1_000 + 20_000 * k + 7, ch: 2, count: c2, gap: false }).unwrap();
        w.write_cycle(Cycle {
            cycle: k,
            t: 20_000 * (k + 1),
            ch1: c1,
            ch2: Some(c2),
            u: (k % 3 != 0).then_some(0.01 * k as f64),
            x_est: Some(c1 as f64 + 0.25),
            v_est: Some(-3.5),
            a_est: None,
            flags: Some(if k % 4 == 0 { 0b10 | (1 << 25) } else { 0 }),
            lost: Some(u64::from(gap) * 6),
        })
        .unwrap();
    }
    w.finish().unwrap();
    Recording::read(dir).unwrap()
}

const PYTHON_LOADER: &str = r#"
import json, math, sys, recording
rec = recording.load(sys.argv[1])
nan = lambda v: None if v is None or (isinstance(v, float) and math.isnan(v)) else v
print(json.dumps({
    "columns": list(rec.cycles.columns),
    "cycle_seconds": [float(v) for v in rec.cycles.seconds],
    "clamped": [bool(v) for v in rec.cycles.flag_clamped],
    "predicted": [bool(v) for v in rec.cycles.flag_predicted],
    "u_missing": [bool(v) for v in rec.cycles.u.isna()],
    "edge_ch": [int(v) for v in rec.edges.ch],
    "edge_seconds": [float(v) for v in rec.edges.seconds],
    "edge_position": [nan(float(v)) for v in rec.edges.position],
    "clock_hz": rec.meta["clock_hz"],
}))
"#;

#[test]
fn the_recording_loader_agrees_with_the_recording_crate() {
    if !python_ready() {
        return;
    }
    let sb = Sandbox::new("py-rec");
    let dir = sb.path("rec");
    let rec = write_recording(&dir);
    let out =
        run_python(&["-c", PYTHON_LOADER, &dir.display().to_string()], Duration::from_secs(120));
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let clock = rec.meta.clock_hz;
    assert_eq!(v["clock_hz"].as_f64(), Some(clock));
    let columns: Vec<&str> =
        v["columns"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert!(!columns.contains(&"flags"), "{columns:?}");
    assert!(columns.contains(&"estimate_flags"), "{columns:?}");

    let floats = |key: &str| -> Vec<Option<f64>> {
        v[key].as_array().unwrap().iter().map(|x| x.as_f64()).collect()
    };
    let bools = |key: &str| -> Vec<bool> {
        v[key].as_array().unwrap().iter().map(|x| x.as_bool().unwrap()).collect()
    };
    let seconds: Vec<Option<f64>> = rec.cycles.iter().map(|c| Some(c.t as f64 / clock)).collect();
    assert_eq!(floats("cycle_seconds"), seconds);
    let flag = |bit: u32| -> Vec<bool> {
        rec.cycles.iter().map(|c| c.flags.unwrap() & bit != 0).collect()
    };
    assert_eq!(bools("clamped"), flag(shm_schema::FLAG_CLAMPED));
    assert_eq!(bools("predicted"), flag(shm_schema::FLAG_PREDICTED));
    let u_missing: Vec<bool> = rec.cycles.iter().map(|c| c.u.is_none()).collect();
    assert_eq!(bools("u_missing"), u_missing);

    // Edge positions, channel by channel in file order, as the recording crate gives them.
    let edge_ch: Vec<u64> =
        v["edge_ch"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    let python_positions = floats("edge_position");
    let python_seconds = floats("edge_seconds");
    // The values of one channel's edges, in file order.
    let of_channel = |values: &[Option<f64>], ch: u8| -> Vec<Option<f64>> {
        edge_ch.iter().zip(values).filter(|(c, _)| **c == u64::from(ch)).map(|(_, v)| *v).collect()
    };
    for ch in [1u8, 2] {
        let rust: Vec<Option<f64>> = rec.edge_positions(ch).iter().map(|p| p.position).collect();
        assert_eq!(of_channel(&python_positions, ch), rust, "channel {ch}");
        assert_eq!(rec.edge_gaps.len(), 1);
        assert!(rust.iter().filter(|p| p.is_some()).count() > 100);
        let rust_seconds: Vec<Option<f64>> =
            rec.edges_of(ch).map(|e| Some(e.t as f64 / clock)).collect();
        assert_eq!(of_channel(&python_seconds, ch), rust_seconds, "channel {ch}");
    }
}
