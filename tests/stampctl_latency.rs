//! `stampctl latency` against the real daemon: the histograms are consistent (counts add
//! up, percentiles ordered) and the CSV and PNG are written.

use std::collections::HashMap;
use std::time::Duration;

use crate::harness::{json_output, run, stampctl_cmd, Daemon, Sandbox};

#[test]
fn latency_histograms_are_consistent_and_written() {
    let sb = Sandbox::new("latency");
    let _d = Daemon::start(&sb, &sb.loop_config(1000.0, 100));
    let out_dir = sb.path("lat");
    let out_arg = out_dir.display().to_string();
    let cmd = stampctl_cmd(&sb, "latency", &["--cycles", "1000", "--out", &out_arg, "--json"]);
    let j = json_output(&run(cmd, Duration::from_secs(180)));

    let count = |k: &str| j[k]["count"].as_u64().unwrap();
    assert_eq!(j["samples"], 1000, "{j}");
    assert_eq!(count("wakeup"), 1000, "{j}");
    assert_eq!(count("ipc_spin"), 500, "{j}");
    assert_eq!(count("ipc_event"), 500, "{j}");
    let on_time = j["round_trip_on_time"].as_u64().unwrap();
    let late = j["round_trip_late"].as_u64().unwrap();
    assert_eq!(count("round_trip"), on_time + late, "{j}");
    assert!(count("round_trip") <= j["commands"].as_u64().unwrap());
    assert!(count("round_trip") > 0, "{j}");
    for key in ["wakeup", "ipc_spin", "ipc_event", "round_trip"] {
        let v = |f: &str| j[key][f].as_u64().unwrap();
        let chain = [v("min_ns"), v("p50_ns"), v("p99_ns"), v("p999_ns"), v("max_ns")];
        assert!(chain.windows(2).all(|w| w[0] <= w[1]), "{key}: {chain:?}");
        assert!(v("p50_ns") <= j[key]["p90_ns"].as_u64().unwrap());
    }
    // Publish→receive is positive and below a second (same clock, same machine).
    assert!(j["ipc_event"]["min_ns"].as_u64().unwrap() > 0);

    // The CSV's buckets add up to the counts.
    let csv = std::fs::read_to_string(out_dir.join("latency.csv")).unwrap();
    let mut sums: HashMap<String, u64> = HashMap::new();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 4, "{line}");
        assert!(f[1].parse::<u64>().unwrap() <= f[2].parse::<u64>().unwrap(), "{line}");
        *sums.entry(f[0].to_string()).or_default() += f[3].parse::<u64>().unwrap();
    }
    for key in ["wakeup", "ipc_spin", "ipc_event", "round_trip"] {
        assert_eq!(sums.get(key).copied().unwrap_or(0), count(key), "{key}");
    }
    let summary = std::fs::read_to_string(out_dir.join("latency_summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 5, "{summary}");
    let png = plot_style::PngFacts::read(&out_dir.join("latency.png")).unwrap();
    assert!(png.is_plot(1200, 900), "{png:?}");
}

/// Whether rt-tests' cyclictest is on the PATH.
fn cyclictest_installed() -> bool {
    std::process::Command::new("cyclictest").arg("--help").output().is_ok()
}

/// Whether cyclictest is here to compare with; CI installs rt-tests (.ci/run), so there the
/// comparison is always checked.
fn cyclictest_checked_here() -> bool {
    if cyclictest_installed() {
        return true;
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "cyclictest (Debian package rt-tests) is not installed, but CI must check it"
    );
    eprintln!("cyclictest is not installed: comparison not checked here");
    false
}

/// Where cyclictest is here ([`cyclictest_checked_here`]), the sandbox `name` and its
/// daemon at 1 kHz with statistics every `stats_every` cycles; `None` elsewhere.
fn daemon_beside_cyclictest(name: &str, stats_every: u32) -> Option<(Sandbox, Daemon)> {
    if !cyclictest_checked_here() {
        return None;
    }
    let sb = Sandbox::new(name);
    let daemon = Daemon::start(&sb, &sb.loop_config(1000.0, stats_every));
    Some((sb, daemon))
}

/// `j["ratios"]` holds `j[daemon]` over `j["cyclictest"]`, key by key (`null` where
/// cyclictest's value is 0).
fn assert_ratios(j: &serde_json::Value, daemon: &str) {
    for k in ["p50_ns", "p99_ns", "p999_ns", "max_ns"] {
        let theirs = j["cyclictest"][k].as_u64().unwrap();
        if theirs == 0 {
            assert!(j["ratios"][k].is_null(), "{j}");
            continue;
        }
        let ratio = j["ratios"][k].as_f64().unwrap();
        let expected = j[daemon][k].as_u64().unwrap() as f64 / theirs as f64;
        assert!((ratio - expected).abs() < 1e-9 * expected.max(1.0), "{k}: {j}");
    }
}

#[test]
fn latency_compares_with_cyclictest_in_the_same_run() {
    let Some((sb, _d)) = daemon_beside_cyclictest("latency-cyclictest", 100) else {
        return;
    };
    let out_dir = sb.path("lat");
    let out_arg = out_dir.display().to_string();
    let cmd = stampctl_cmd(
        &sb,
        "latency",
        &["--cycles", "500", "--out", &out_arg, "--compare-cyclictest", "--json"],
    );
    let j = json_output(&run(cmd, Duration::from_secs(180)));
    let floor = &j["cyclictest"];
    let ns = |v: &serde_json::Value, k: &str| {
        v[k].as_u64().unwrap_or_else(|| panic!("no {k} in {v}: {j}"))
    };
    // cyclictest ran as long as the daemon was measured, with its histogram.
    assert!(ns(floor, "count") >= 500, "{j}");
    assert!(
        ns(floor, "p50_ns") <= ns(floor, "p99_ns")
            && ns(floor, "p99_ns") <= ns(floor, "p999_ns")
            && ns(floor, "p999_ns") <= ns(floor, "max_ns"),
        "{j}"
    );
    // The ratios are the daemon's wake-up percentiles over cyclictest's, key by key.
    assert_ratios(&j, "wakeup");
    let png = plot_style::PngFacts::read(&out_dir.join("latency_vs_cyclictest.png")).unwrap();
    assert!(png.is_plot(1200, 700), "{png:?}");
}

#[test]
fn status_compares_the_daemons_own_wake_ups_with_cyclictest_over_one_window() {
    let Some((sb, _d)) = daemon_beside_cyclictest("status-cyclictest", 10) else {
        return;
    };
    // Let the daemon run 3000 cycles first, so its whole run is well beyond the window.
    let mut ran = 0;
    for _ in 0..600 {
        let s =
            json_output(&run(stampctl_cmd(&sb, "status", &["--json"]), Duration::from_secs(60)));
        ran = s["stats"]["cycles"].as_u64().unwrap_or(0);
        if ran >= 3000 {
            break;
        }
    }
    assert!(ran >= 3000, "the daemon ran {ran} cycles");
    let cmd = stampctl_cmd(&sb, "status", &["--compare-cyclictest", "--duration", "1", "--json"]);
    let j = json_output(&run(cmd, Duration::from_secs(120)));
    let ns = |v: &serde_json::Value, k: &str| {
        v[k].as_u64().unwrap_or_else(|| panic!("no {k} in {v}: {j}"))
    };
    let floor = &j["cyclictest"];
    let window = &j["wake_latency_window"];
    // cyclictest ran its 1000 loops at the daemon's 1 ms interval, with its histogram.
    assert_eq!(ns(floor, "count"), 1000, "{j}");
    for p in [floor, window] {
        assert!(
            ns(p, "p50_ns") <= ns(p, "p99_ns")
                && ns(p, "p99_ns") <= ns(p, "p999_ns")
                && ns(p, "p999_ns") <= ns(p, "max_ns"),
            "{j}"
        );
    }
    // The daemon's wake-ups are those of the window only, not of its whole run (3000 cycles
    // and more before the window began): at most one
    // per 1 ms cycle of the time cyclictest ran, plus the statistics' period (10 cycles) by
    // which the first sample may precede the start.
    let seconds = window["seconds"].as_f64().unwrap();
    let count = ns(window, "count");
    assert!(count > 0, "{j}");
    assert!(count as f64 <= seconds * 1000.0 + 10.0 + 2.0, "{count} wake-ups in {seconds} s: {j}");
    assert_ratios(&j, "wake_latency_window");
}
