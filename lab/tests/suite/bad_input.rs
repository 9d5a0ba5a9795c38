//! Bad input: recordings and model files that break their format give errors naming the
//! file, the line and what is wrong.

use crate::common;

use std::fs;
use std::path::{Path, PathBuf};

use lab::Model;

fn clean(dir: &Path) -> PathBuf {
    let text =
        common::scenario(common::PROFILE, "", "").replace("duration = 2.0", "duration = 0.05");
    common::record(&text, dir, "rec")
}

fn edit(path: &Path, f: impl Fn(&str) -> String) {
    let text = fs::read_to_string(path).unwrap();
    fs::write(path, f(&text)).unwrap();
}

/// Rewrites the lines of `path` with `f`, returning what `f` returns.
fn edit_lines<R>(path: &Path, f: impl FnOnce(&mut Vec<String>) -> R) -> R {
    let text = fs::read_to_string(path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let r = f(&mut lines);
    fs::write(path, lines.join("\n") + "\n").unwrap();
    r
}

fn error_of(dir: &Path) -> String {
    match lab::open(dir) {
        Ok(_) => panic!("{} was accepted", dir.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_missing_column_is_named_with_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = clean(tmp.path());
    edit(&rec.join("cycles.csv"), |t| t.replacen("cycle,t,ch1", "cycle,time,ch1", 1));
    let e = error_of(&rec);
    assert!(
        e.contains("cycles.csv") && e.contains("`t`") || e.contains("\"t\"") || e.contains(" t "),
        "{e}"
    );
}

#[test]
fn time_going_backwards_names_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = clean(tmp.path());
    edit_lines(&rec.join("edges.csv"), |lines| lines.swap(10, 11));
    let e = error_of(&rec);
    assert!(
        e.contains("edges.csv") && e.contains(":11")
            || e.contains("line 11")
            || e.contains(":12")
            || e.contains("line 12"),
        "{e}"
    );
}

#[test]
fn a_count_jump_names_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = clean(tmp.path());
    let k = edit_lines(&rec.join("edges.csv"), |lines| {
        // Rows of channel 1 (the second cell; a count of 1 elsewhere in the row is no match).
        let ch1 = |l: &str| l.split(',').nth(1) == Some("1");
        let k = lines.iter().position(|l| ch1(l)).unwrap() + 3;
        let k = (k..lines.len()).find(|i| ch1(&lines[*i])).unwrap();
        let mut cells: Vec<String> = lines[k].split(',').map(String::from).collect();
        cells[2] = (cells[2].parse::<i64>().unwrap() + 5).to_string();
        lines[k] = cells.join(",");
        k
    });
    let e = error_of(&rec);
    assert!(e.contains("edges.csv") && e.contains(&(k + 1).to_string()), "line {}: {e}", k + 1);
}

#[test]
fn a_truncated_last_row_names_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = clean(tmp.path());
    let path = rec.join("cycles.csv");
    let text = fs::read_to_string(&path).unwrap();
    let cut = text.trim_end().rfind(',').unwrap();
    fs::write(&path, &text[..cut]).unwrap();
    let e = error_of(&rec);
    let last = text.trim_end().lines().count();
    assert!(e.contains("cycles.csv") && e.contains(&last.to_string()), "line {last}: {e}");
}

#[test]
fn a_recording_without_reference_is_refused_plainly() {
    let tmp = tempfile::tempdir().unwrap();
    let text = common::scenario(common::PROFILE, "", "")
        .replace("duration = 2.0", "duration = 0.05")
        .replace("[encoders.ch2]\nlines = 5000\nmount = \"load\"\n\n[encoders.ch2.jitter]\nsigma = 20e-9\n", "");
    let rec = common::record(&text, tmp.path(), "alone");
    let e = error_of(&rec);
    assert!(e.contains("no reference channel 2"), "{e}");
}

fn model_error(text: &str) -> String {
    match Model::parse(text, Path::new("m.toml")) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn model_errors_name_file_line_and_key() {
    // The model file, where its error is, what the error names.
    for (text, at, key) in [
        ("format = \"stamp-lab-model/1\"\n\n[eccentricty]\namplitude = 1.0\n", 3, "eccentricty"),
        (
            "format = \"stamp-lab-model/1\"\n[eccentricity]\nphase = 0.0\namplitude = -1.0\n",
            4,
            "eccentricity.amplitude",
        ),
        (
            "format = \"stamp-lab-model/1\"\ncounts_per_rev = 8\n[line_errors]\noffsets = [0.0, 1.0]\n",
            4,
            "line_errors.offsets",
        ),
        ("format = \"something-else\"\n", 1, "format"),
        ("format = \"stamp-lab-model/1\"\n[delay]\nseconds = \"soon\"\n", 3, ""),
    ] {
        let e = model_error(text);
        assert!(e.starts_with(&format!("m.toml:{at}:")) && e.contains(key), "{e}");
    }
}

#[test]
fn a_model_for_another_encoder_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("m.toml");
    fs::write(&path, "format = \"stamp-lab-model/1\"\ncounts_per_rev = 1000\n").unwrap();
    let e = lab::load_model(Some(&path), 400, 1000.0).unwrap_err().to_string();
    assert!(e.contains("m.toml") && e.contains("counts_per_rev") && e.contains("400"), "{e}");
}

#[test]
fn a_model_round_trips_through_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("m.toml");
    let mut m = Model { counts_per_rev: Some(8), ..Model::default() };
    m.eccentricity = Some(lab::Eccentricity { amplitude: 0.25, phase: -1.5 });
    m.line_errors =
        Some(lab::LineErrors { offsets: vec![0.01, -0.01, 0.0, 0.0, 0.02, -0.02, 0.0, 0.0] });
    m.clock_drift = Some(lab::ClockDrift { ppm: 12.5 });
    m.save(&path).unwrap();
    assert_eq!(Model::load(&path).unwrap(), m);
}
