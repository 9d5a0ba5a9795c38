//! The `hw-sim` binary: `record` writes a recording, `--set` overrides keys and rejects
//! unknown ones, and bad scenario files give errors naming the file and the key.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_hw-sim");

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn hw_sim(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = r#"
servo_hz = 1000.0
duration = 0.01
[plant]
kind = "profile"
[plant.profile]
velocity = 10.0
[encoders.ch1]
lines = 100
mount = "motor"
"#;

/// `record` takes `-o` for `--out`, as every other binary of the workspace does.
#[test]
fn record_takes_the_workspace_output_option() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "good.toml", GOOD);
    let out = tmp.path().join("rec");
    let o = hw_sim(&["record", "--scenario", s.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(recording::Recording::read(&out).is_ok());
    let help = hw_sim(&["record", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("-o, --out <DIR>"));
}

#[test]
fn record_writes_a_readable_recording_with_the_overrides_applied() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "good.toml", GOOD);
    let out = tmp.path().join("rec");
    let o = hw_sim(&[
        "record",
        "--scenario",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "encoders.ch1.lines=200",
        "--set",
        "duration=0.02",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rec = recording::Recording::read(&out).unwrap();
    assert_eq!(rec.meta.ch1.counts_per_rev, 800);
    assert_eq!(rec.cycles.len(), 20);
    assert_eq!(rec.meta.source.extra["scenario"].as_str(), Some("good"));
    assert!(recording::truth_paths(&out).cycles.exists());
    // Not over an existing recording.
    let again =
        hw_sim(&["record", "--scenario", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!again.status.success());
}

#[test]
fn a_truth_file_that_cannot_be_written_leaves_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "good.toml", GOOD);
    let out = tmp.path().join("rec");
    // Someone else's file where the edge truth would go: refused, and neither the recording
    // directory nor the cycle truth created before it is left (the retry would fail on them).
    let edges = recording::truth_paths(&out).edges;
    std::fs::write(&edges, "not ours\n").unwrap();
    let args = ["record", "--scenario", s.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let o = hw_sim(&args);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("truth-edges.csv"), "{err}");
    let mut left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(left, ["good.toml", "rec.truth-edges.csv"]);
    assert_eq!(std::fs::read_to_string(&edges).unwrap(), "not ours\n");
    // Out of the way, the retry succeeds.
    std::fs::remove_file(&edges).unwrap();
    let o = hw_sim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    recording::Recording::read(&out).unwrap();
}

#[test]
fn set_rejects_unknown_keys_and_bad_values_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "good.toml", GOOD);
    let s = s.to_str().unwrap();
    let o = hw_sim(&["show", "--scenario", s, "--set", "encoders.ch1.eccentricty.amplitude=0.2"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--set encoders.ch1.eccentricty.amplitude=0.2"), "{e}");
    assert!(e.contains("eccentricty"), "{e}");
    let o = hw_sim(&["show", "--scenario", s, "--set", "servo_hz=fast"]);
    let e = stderr(&o);
    assert!(!o.status.success() && e.contains("servo_hz"), "{e}");
    let o = hw_sim(&["show", "--scenario", s, "--set", "encoders.ch1.lines=0"]);
    let e = stderr(&o);
    assert!(!o.status.success() && e.contains("encoders.ch1.lines"), "{e}");
    let o = hw_sim(&["show", "--scenario", s, "--set", "duration"]);
    assert!(!o.status.success() && stderr(&o).contains("KEY=VALUE"));
}

#[test]
fn set_overrides_effects_absent_from_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "good.toml", GOOD);
    let o = hw_sim(&[
        "show",
        "--scenario",
        s.to_str().unwrap(),
        "--set",
        "encoders.ch1.eccentricity.amplitude=0.2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let shown: toml::Table = String::from_utf8(o.stdout).unwrap().parse().unwrap();
    let ecc = &shown["encoders"]["ch1"]["eccentricity"];
    assert_eq!(ecc["amplitude"].as_float(), Some(0.2));
    assert_eq!(ecc["phase"].as_float(), Some(0.0));
}

#[test]
fn bad_scenario_files_are_named_with_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let unknown = write(
        tmp.path(),
        "unknown.toml",
        &GOOD.replace("mount = \"motor\"", "mount = \"motor\"\nlins = 3"),
    );
    let o = hw_sim(&["show", "--scenario", unknown.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("unknown.toml") && e.contains("lins"), "{e}");
    let wrong = write(tmp.path(), "wrong.toml", &GOOD.replace("lines = 100", "lines = \"many\""));
    let e = stderr(&hw_sim(&["show", "--scenario", wrong.to_str().unwrap()]));
    assert!(e.contains("wrong.toml") && e.contains("lines"), "{e}");
    let bad = write(
        tmp.path(),
        "bad.toml",
        &GOOD.replace(
            "velocity = 10.0",
            "velocity = 10.0\n[[plant.profile.sine]]\nfrequency = -1.0\namplitude = 1.0",
        ),
    );
    let e = stderr(&hw_sim(&["show", "--scenario", bad.to_str().unwrap()]));
    assert!(e.contains("bad.toml") && e.contains("plant.profile.sine.0.frequency"), "{e}");
    let e = stderr(&hw_sim(&["show", "--scenario", "/nonexistent/x.toml"]));
    assert!(e.contains("/nonexistent/x.toml"), "{e}");
}

#[test]
fn every_shipped_scenario_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(scenarios()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let o = hw_sim(&["show", "--scenario", p.to_str().unwrap()]);
            assert!(o.status.success(), "{}: {}", p.display(), stderr(&o));
            n += 1;
        }
    }
    assert!(n >= 15, "only {n} scenarios");
}
