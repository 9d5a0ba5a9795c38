//! The `stamp-lab` command line: stable JSON, the model file written by `add`, the replay
//! CSV, the report and the steps plot.

use crate::common;

use std::path::Path;
use std::process::Command;

fn stamp_lab(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_stamp-lab"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = stamp_lab(args);
    assert!(ok, "stamp-lab {args:?} failed: {err}");
    serde_json::from_str(&out).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// That `path` is a drawn PNG of `size` (not blank, several colours).
fn is_plot(path: &Path, size: (u32, u32)) {
    let facts = plot_style::PngFacts::read(path).unwrap();
    assert!(facts.is_plot(size.0, size.1), "{}: {facts:?}", path.display());
}

/// The plots of a compare report.
fn assert_report_plots(report: &Path) {
    for f in [
        "residual_vs_time.png",
        "residual_vs_angle.png",
        "orders.png",
        "count_mod_4.png",
        "residual_vs_velocity.png",
        "residual_vs_acceleration.png",
    ] {
        is_plot(&report.join(f), (900, 560));
    }
}

#[test]
fn the_whole_loop_from_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.1\nphase = 0.3\n";
    let rec = common::record(&common::scenario(common::PROFILE, ch1, ""), tmp.path(), "rec");
    let model = tmp.path().join("m.toml");
    let csv = tmp.path().join("out.csv");
    let report = tmp.path().join("report");

    let c = json(&["compare", s(&rec), "--json", "--report", s(&report)]);
    for key in [
        "rms",
        "max",
        "edges",
        "noise_floor",
        "by_time",
        "orders",
        "by_count_mod_4",
        "by_velocity",
        "by_acceleration",
        "near_reversals",
        "standstill",
        "worst_segments",
        "freeze",
    ] {
        assert!(c.get(key).is_some(), "compare JSON lacks {key}: {c}");
    }
    assert_eq!(c["orders"][0]["order"], 1, "the once-per-revolution order stands out");
    assert!(report.join("index.md").metadata().unwrap().len() > 100);
    assert_report_plots(&report);

    let d = json(&["diagnose", s(&rec), "--json"]);
    assert!(d["rms_before"].as_f64().unwrap() > 0.05);
    let first = &d["candidates"][0];
    assert_eq!(first["effect"], "eccentricity");
    let x = first["explained"].as_f64().unwrap();
    assert!((0.9..=1.0).contains(&x), "explained {x}");
    assert!(
        first["params"]["amplitude"].as_f64().is_some()
            && first["cause"].as_str().unwrap().contains("off-centre")
    );
    assert!(first["rms_after"].as_f64().is_some());

    let added = tmp.path().join("added");
    let (ok, _, err) = stamp_lab(&[
        "add",
        s(&rec),
        "--effect",
        "eccentricity",
        "-o",
        s(&model),
        "--report",
        s(&added),
    ]);
    assert!(ok, "{err}");
    // add's report: the new model over the one it started from, in the palette's colours.
    assert_report_plots(&added);
    let page = std::fs::read_to_string(added.join("index.md")).unwrap();
    assert!(page.contains("Before (drawn underneath in the plots): **ideal**"), "{page}");
    let time = plot_style::PngFacts::read(&added.join("residual_vs_time.png")).unwrap();
    for colour in [plot_style::palette::BEFORE, plot_style::palette::AFTER] {
        assert!(time.pixels_of(colour) > 20, "{colour:?} missing: {time:?}");
    }
    let text = std::fs::read_to_string(&model).unwrap();
    assert!(text.contains("[eccentricity]") && text.contains("counts_per_rev = 400"), "{text}");

    let after = json(&["compare", s(&rec), "--model", s(&model), "--json"]);
    assert!(after["rms"].as_f64().unwrap() * 5.0 < c["rms"].as_f64().unwrap());
    assert_eq!(after["model"][0], "eccentricity");

    let r0 = json(&["replay", s(&rec), "--order", "2", "--stamps", "3", "-o", s(&csv), "--json"]);
    let r1 = json(&[
        "replay",
        s(&rec),
        "--model",
        s(&model),
        "--order",
        "2",
        "--stamps",
        "3",
        "-o",
        s(&csv),
        "--json",
    ]);
    for key in ["rms_position", "rms_velocity", "rms_quantized"] {
        assert!(r1[key].as_f64().is_some(), "replay JSON lacks {key}");
    }
    assert!(r1["rms_position"].as_f64().unwrap() * 3.0 < r0["rms_position"].as_f64().unwrap());
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert!(rows.starts_with("cycle,t,ch1,x_est,v_est"), "{}", &rows[..60]);
    assert_eq!(rows.lines().count(), 2001, "a row per cycle and the header");

    let skip =
        json(&["replay", s(&rec), "--model", s(&model), "--skip", "1", "-o", s(&csv), "--json"]);
    assert!(skip["rms_position"].as_f64().is_some());

    let plot = tmp.path().join("steps.png");
    let steps = json(&[
        "steps",
        s(&rec),
        "--effect",
        "eccentricity",
        "--effect",
        "quadrature_phase",
        "--plot",
        s(&plot),
        "--json",
    ]);
    let rms: Vec<f64> =
        steps.as_array().unwrap().iter().map(|st| st["rms"].as_f64().unwrap()).collect();
    assert_eq!(rms.len(), 3);
    assert!(rms[1] * 5.0 < rms[0] && rms[2] <= rms[1] * 1.01, "{rms:?}");
    is_plot(&plot, (900, 560));
}

#[test]
fn a_row_cut_off_by_a_killed_writer_is_dropped_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = common::record(&common::scenario(common::PROFILE, "", ""), tmp.path(), "rec");
    let whole = json(&["compare", s(&rec), "--json"]);
    // A complete recording is used to its last period: as many seconds as it spans.
    let seconds = |key: &str| whole["coverage"][key].as_f64().unwrap();
    assert!(
        (seconds("seconds_used") - seconds("seconds_total")).abs() < 1e-9,
        "{}",
        whole["coverage"]
    );
    // What `kill -9` of a writer can leave: the last row of each file without its end.
    for file in ["cycles.csv", "edges.csv"] {
        let path = rec.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let cut = text.trim_end().rfind(',').unwrap();
        std::fs::write(&path, &text[..cut]).unwrap();
    }
    let (ok, out, err) = stamp_lab(&["compare", s(&rec), "--json"]);
    assert!(ok, "{err}");
    for file in ["cycles.csv", "edges.csv"] {
        assert!(
            err.contains("warning:") && err.contains(file) && err.contains("truncated final row"),
            "{err}"
        );
    }
    let cut: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The cut row is left out, nothing else.
    let cycles = |j: &serde_json::Value| j["coverage"]["cycles_present"].as_u64().unwrap();
    assert_eq!(cycles(&cut) + 1, cycles(&whole));
}

#[test]
fn bad_arguments_and_files_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let (ok, _, err) = stamp_lab(&["compare", s(&tmp.path().join("nope"))]);
    assert!(!ok && err.contains("nope") && err.contains("meta.toml"), "{err}");
    let (ok, _, err) = stamp_lab(&["add", s(tmp.path()), "--effect", "wobble", "-o", "x.toml"]);
    assert!(!ok && err.contains("wobble") && err.contains("eccentricity"), "{err}");
    let rec = common::record(
        &common::scenario(common::PROFILE, "", "").replace("duration = 2.0", "duration = 0.1"),
        tmp.path(),
        "rec",
    );
    let model = tmp.path().join("bad.toml");
    std::fs::write(
        &model,
        "format = \"stamp-lab-model/1\"\n[torsion]\ncounts_per_volt = \"many\"\n",
    )
    .unwrap();
    let (ok, _, err) = stamp_lab(&["compare", s(&rec), "--model", s(&model)]);
    assert!(!ok && err.contains("bad.toml:3:"), "{err}");
}
