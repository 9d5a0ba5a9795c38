//! `stamp-lab estimators` and `replay --estimator`: the user's own estimator choice on the
//! thesis scenario (hw-sim/scenarios/thesis-4-2-1.toml), clean and with edge noise.

use std::path::{Path, PathBuf};
use std::process::Command;

use lab::{Choice, Model};

/// The thesis scenario for 0.2 s (2000 cycles at 10 kHz), with `jitter` seconds of edge
/// noise on channel 1 (none: as shipped).
fn thesis(dir: &Path, name: &str, jitter: Option<f64>) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios/thesis-4-2-1.toml");
    let mut text = std::fs::read_to_string(path).unwrap();
    if let Some(s) = jitter {
        text += &format!("\n[encoders.ch1.jitter]\nsigma = {s:e}\n");
    }
    let scenario = hw_sim::Scenario::parse(&text, name, &["duration=0.2".to_string()]).unwrap();
    let out = dir.join(name);
    hw_sim::record(&scenario, &out, &mut |_, _| {}).unwrap();
    out
}

fn rank(rec: &Path) -> lab::EstimatorsReport {
    let (r, data) = lab::open(rec).unwrap();
    lab::estimators(&r, &data, &Model::default(), &mut |_, _| {}).unwrap()
}

fn window(r: &lab::Ranked) -> u32 {
    r.setting.split_whitespace().rev().find_map(|w| w.parse::<u32>().ok()).unwrap_or(0)
}

#[test]
fn the_thesis_scenario_ranks_order_3_first_and_noise_asks_for_a_longer_window() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = rank(&thesis(tmp.path(), "clean", None));
    let best = &clean.ranked[0];
    assert_eq!(best.estimator, "fit", "{}", clean.text());
    assert!(best.setting.starts_with("order 3"), "{}", clean.text());
    assert_eq!((best.rank_position, best.rank_velocity), (1, 1));
    // The section the daemon takes: its keys, order 3 through 4 or 5 stamps.
    let config: toml::Table = clean.config.parse().unwrap();
    let e = config["estimator"].as_table().unwrap();
    assert_eq!(e["order"].as_integer(), Some(3), "{}", clean.config);
    let stamps = e["stamps"].as_integer().unwrap();
    assert!((4..=5).contains(&stamps), "{}", clean.config);
    assert_eq!(e["clock_hz"].as_float(), Some(20e6));
    // The fixed fit that ranked first, not the daemon's adaptive default.
    assert_eq!(e["adaptive"].as_bool(), Some(false), "{}", clean.config);
    assert_eq!(e.len(), 4);
    // Every estimator was scored, the baselines well behind.
    for name in ["adaptive", "count", "finite-difference", "inverse-time", "hostmot2", "kalman"] {
        assert!(clean.ranked.iter().any(|r| r.estimator == name), "{name}");
    }
    let count = clean.ranked.iter().find(|r| r.estimator == "count").unwrap();
    assert!(count.rms_position > 100.0 * best.rms_position);

    // 200 ns of edge noise: averaging over more stamps pays.
    let noisy = rank(&thesis(tmp.path(), "noisy", Some(200e-9)));
    let nbest = &noisy.ranked[0];
    assert!(matches!(nbest.estimator, "fit" | "adaptive"), "{}", noisy.text());
    assert!(
        window(nbest) > window(best),
        "clean best {} {}, noisy best {} {}",
        best.estimator,
        best.setting,
        nbest.estimator,
        nbest.setting
    );
    // And the section written for the daemon, which keeps 32 stamps, has the longer window too.
    let noisy_config: toml::Table = noisy.config.parse().unwrap();
    let noisy_stamps = noisy_config["estimator"]["stamps"].as_integer().unwrap();
    assert!(noisy_stamps > stamps, "{}\n{}", clean.config, noisy.config);
}

#[test]
fn replay_runs_the_chosen_estimator_and_the_cli_writes_plot_and_config() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = thesis(tmp.path(), "clean", None);
    let (r, data) = lab::open(&rec).unwrap();
    let ideal = Model::default();
    let run = |c: Choice| {
        lab::replay_with(&r, Some(&data), &ideal, c, lab::StoreMode::Recorded, &mut |_, _| {})
            .unwrap()
            .1
    };
    let fit = run("fit".parse().unwrap());
    let count = run("count".parse().unwrap());
    let kalman = run(Choice::Kalman { jerk_psd: 1e18 });
    assert!(fit.rms_position.unwrap() < count.rms_position.unwrap());
    assert!(kalman.rms_position.unwrap() < count.rms_position.unwrap());
    assert_eq!(fit.rms_quantized, count.rms_quantized);
    assert!("lstsq".parse::<Choice>().is_err());

    let exe = env!("CARGO_BIN_EXE_stamp-lab");
    let out = Command::new(exe)
        .arg("replay")
        .arg(&rec)
        .args(["--estimator", "kalman", "--jerk-psd", "1e18", "--json", "-o"])
        .arg(tmp.path().join("k.csv"))
        .output()
        .unwrap();
    testkit::assert_success(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = j["rms_position"].as_f64().unwrap();
    assert!((p - kalman.rms_position.unwrap()).abs() < 1e-12, "{j}");

    let bad = Command::new(exe)
        .arg("replay")
        .arg(&rec)
        .args(["--estimator", "lstsq", "-o"])
        .arg(tmp.path().join("x.csv"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("hostmot2"));

    let (png, cfg) = (tmp.path().join("e.png"), tmp.path().join("e.toml"));
    let out = Command::new(exe)
        .arg("estimators")
        .arg(&rec)
        .arg("--plot")
        .arg(&png)
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    testkit::assert_success(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("| 1 | fit | order 3"));
    let facts = plot_style::PngFacts::read(&png).unwrap();
    assert!(facts.is_plot(960, 640), "{facts:?}");
    assert!(std::fs::read_to_string(&cfg)
        .unwrap()
        .starts_with("[estimator]\nadaptive = false\norder = 3"));
}
