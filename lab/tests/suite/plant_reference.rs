//! Encoder effects without a reference encoder: diagnose against the plant reference (a
//! smoother over channel 1's stamps driven by the plant model) on hw-sim recordings with motor
//! dynamics and no channel 2.

use crate::common;

use std::path::Path;

use lab::analog::Plant;
use lab::{Data, Effect, Model, ReferenceKind};

/// The test world `motor-sine-command-ch1-only` (a rigid motor at about 20 rad/s, a 2 Hz
/// command swing on top, channel 1 only, with edge jitter) with the tables `extra` appended.
fn scenario(extra: &str) -> String {
    let path = testkit::scenario("tests/motor-sine-command-ch1-only");
    std::fs::read_to_string(path).unwrap() + extra
}

/// The simulated motor as the lab's plant, in channel-1 counts.
fn plant() -> Plant {
    Plant {
        j: 1e-5,
        b_f: 1e-4,
        k_t: 0.05,
        current_per_volt: 0.1,
        q: 1e-7,
        r: 0.01,
        ..Plant::default()
    }
}

/// Records `text` with hw-sim into `dir/name` and reads it back.
fn record(text: &str, dir: &Path, name: &str) -> recording::Recording {
    recording::Recording::read(&common::record(text, dir, name)).unwrap()
}

#[test]
fn eccentricity_is_found_without_channel_2_and_flagged_ambiguous() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record(
        &scenario("[encoders.ch1.eccentricity]\namplitude = 0.1\nphase = 0.5\n"),
        dir.path(),
        "ecc",
    );
    assert!(rec.meta.ch2.is_none());
    assert!(matches!(Data::new(&rec), Err(lab::LabError::NoReference)));
    let data = Data::with_plant(&rec, &plant()).unwrap();
    assert_eq!(data.reference, ReferenceKind::Plant);
    let d = lab::diagnose(&data, &Model::default());
    eprintln!("{}", d.text());
    let first = d.candidates.first().expect("a candidate");
    assert_eq!(first.effect, Effect::Eccentricity, "{}", d.text());
    let amplitude = first.params["amplitude"].as_f64().unwrap();
    assert!((amplitude - 0.1).abs() < 0.03, "amplitude {amplitude}");
    assert!(first.ambiguous_with.as_deref().unwrap().contains("velocity ripple"));
    assert!(d.verdict.contains("Ambiguous"), "{}", d.verdict);
    let json = serde_json::to_value(&d).unwrap();
    assert!(json["candidates"][0]["ambiguous_with"].is_string());
    assert_eq!(json["reference"], "plant smoother over ch1 stamps");
}

#[test]
fn a_clean_recording_gives_no_significant_candidate() {
    let dir = tempfile::tempdir().unwrap();
    // With a channel 2 too: `--reference plant` ignores it.
    let rec =
        record(&scenario("[encoders.ch2]\nlines = 5000\nmount = \"load\"\n"), dir.path(), "clean");
    assert_eq!(Data::new(&rec).unwrap().reference, ReferenceKind::Stamps);
    let data = Data::with_plant(&rec, &plant()).unwrap();
    assert_eq!(data.reference, ReferenceKind::Plant);
    let d = lab::diagnose(&data, &Model::default());
    eprintln!("{}", d.text());
    assert!(d.candidates.is_empty(), "{}", d.text());
    assert!(d.rms_before < 0.01, "{}", d.rms_before);
}

#[test]
fn the_cli_uses_the_plant_reference_without_channel_2() {
    let dir = tempfile::tempdir().unwrap();
    record(
        &scenario("[encoders.ch1.eccentricity]\namplitude = 0.1\nphase = 0.5\n"),
        dir.path(),
        "ecc",
    );
    let rec = dir.path().join("ecc");
    let plant_file = dir.path().join("plant.toml");
    plant().save(&plant_file).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_stamp-lab")).args(args).output().unwrap()
    };
    let (rec_s, plant_s) = (rec.to_str().unwrap(), plant_file.to_str().unwrap());
    // `command` on the recording with the plant file, then `more`.
    let with_plant = |command: &str, more: &[&str]| {
        run(&[&[command, rec_s, "--plant", plant_s][..], more].concat())
    };
    let refused = run(&["diagnose", rec_s]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--plant"));
    let ch2_only = with_plant("diagnose", &["--reference", "ch2"]);
    assert!(!ch2_only.status.success());
    let out = with_plant("diagnose", &["--json"]);
    testkit::assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["candidates"][0]["effect"], "eccentricity");
    assert!(json["candidates"][0]["ambiguous_with"].is_string());
    let model = dir.path().join("m.toml");
    let model_s = model.to_str().unwrap();
    let add = with_plant("add", &["--effect", "eccentricity", "-o", model_s]);
    testkit::assert_success(&add);
    let cmp = with_plant("compare", &["--model", model_s, "--json"]);
    let c: serde_json::Value = serde_json::from_slice(&cmp.stdout).unwrap();
    assert_eq!(c["reference"], "plant smoother over ch1 stamps");
    assert!(c["rms"].as_f64().unwrap() < 0.02, "{}", c["rms"]);
}

#[test]
fn a_once_per_revolution_torque_ripple_looks_like_eccentricity_and_is_flagged() {
    // No encoder error at all: the shaft's velocity ripples once per revolution (cogging of
    // period 1 that the plant file lacks). Against channel 2 the residual is clean; against the
    // plant reference it is an eccentricity, and diagnose says it may be this ripple.
    let dir = tempfile::tempdir().unwrap();
    let text = scenario(
        "[encoders.ch2]\nlines = 5000\nmount = \"load\"\n\n\
         [plant.motor.cogging]\namplitude = 6e-6\nperiods = 1\n",
    );
    let rec = record(&text, dir.path(), "ripple");
    let against_ch2 = lab::diagnose(&Data::new(&rec).unwrap(), &Model::default());
    assert!(
        against_ch2.candidates.iter().all(|c| c.effect != Effect::Eccentricity),
        "{}",
        against_ch2.text()
    );
    let d = lab::diagnose(&Data::with_plant(&rec, &plant()).unwrap(), &Model::default());
    eprintln!("{}\n{}", against_ch2.text(), d.text());
    let first = d.candidates.first().expect("a candidate");
    assert_eq!(first.effect, Effect::Eccentricity, "{}", d.text());
    assert!(first.ambiguous_with.is_some());
}
