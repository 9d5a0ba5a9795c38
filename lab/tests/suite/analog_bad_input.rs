//! Bad analog input gets a clear error naming the file, the line and what is wrong.

use crate::analog_common;

use analog_common::{record, Setup};
use lab::analog::{AnalogInput, Plant};

fn error_of(setup: Setup, name: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let rec = record(&setup, dir.path(), name);
    AnalogInput::read(&rec, Plant::default().current_per_volt).unwrap_err().to_string()
}

#[test]
fn saturated_adc_is_an_error() {
    let e = error_of(Setup { gain: 1.5, ..Setup::default() }, "sat");
    assert!(e.contains("analog.csv:") && e.contains("saturated"), "{e}");
}

#[test]
fn dead_channel_is_an_error() {
    let e = error_of(Setup { dead_b: true, ..Setup::default() }, "dead");
    assert!(e.contains("adc_b is dead"), "{e}");
}

#[test]
fn zero_radius_is_an_error_at_its_line() {
    let e = error_of(Setup { zero_radius_at: Some(500), ..Setup::default() }, "zero");
    // Sample 500 is line 502 (the header is line 1).
    assert!(e.contains("analog.csv:502:") && e.contains("radius"), "{e}");
}

#[test]
fn malformed_rows_and_missing_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record(&Setup::default(), dir.path(), "bad");
    let path = rec.join("analog.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[10] = "9,200000,12x,2048".into();
    std::fs::write(&path, lines.join("\n")).unwrap();
    let e = AnalogInput::read(&rec, 0.1).unwrap_err().to_string();
    assert!(e.contains("analog.csv:11:") && e.contains("adc_a") && e.contains("12x"), "{e}");
    std::fs::write(&path, "cycle,t,adc_a\n").unwrap();
    let e = AnalogInput::read(&rec, 0.1).unwrap_err().to_string();
    assert!(e.contains("analog.csv:1:") && e.contains("adc_b"), "{e}");
    std::fs::remove_file(&path).unwrap();
    let e = AnalogInput::read(&rec, 0.1).unwrap_err().to_string();
    assert!(e.contains("analog.csv"), "{e}");
}

#[test]
fn a_bad_plant_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.toml");
    // The file, and the key its error names.
    for (text, key) in [
        ("[plant]\nj = -1.0\nb_f = 0.0001\nk_t = 0.053\ncurrent_per_volt = 0.1\nq = 1e-4\nr = 0.0025\n", "plant.j"),
        ("[plant]\nj = 1.0\n", "b_f"),
    ] {
        std::fs::write(&p, text).unwrap();
        let e = Plant::load(&p).unwrap_err().to_string();
        assert!(e.contains("p.toml") && e.contains(key), "{e}");
    }
}
