//! `stampd demo`: runs with no configuration and no root, prints live lines and each
//! phase's table (smooth motion, slow reversals) against the simulator's truth, plots the
//! traces, and leaves the recordings behind.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// One phase's table: RMS and max of position, then of velocity, for the fit and for the
/// count (its finite difference in velocity); the printed ratios.
struct PhaseTable {
    cycles: usize,
    fit: Vec<f64>,
    count: Vec<f64>,
    better: Vec<String>,
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace().filter_map(|w| w.parse().ok()).collect()
}

fn phase(stdout: &str, heading: &str) -> PhaseTable {
    let mut lines = stdout.lines().skip_while(|l| !l.starts_with(heading));
    let head = lines.next().unwrap_or_else(|| panic!("no {heading} in\n{stdout}"));
    let cycles =
        head.rsplit(", ").next().and_then(|c| c.strip_suffix(" cycles")).unwrap().parse().unwrap();
    let mut row = |label: &str| {
        let l = lines.next().unwrap();
        assert!(l.trim_start().starts_with(label), "{l}");
        l.to_string()
    };
    row("position");
    let fit = numbers(&row("time-stamp fit"));
    let count = numbers(&row("count"));
    let better = row("fit better by")
        .split_whitespace()
        .filter(|w| w.ends_with('×'))
        .map(String::from)
        .collect();
    assert_eq!((fit.len(), count.len()), (4, 4), "{stdout}");
    PhaseTable { cycles, fit, count, better }
}

#[test]
fn the_demo_runs_reports_and_leaves_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("demo");
    let mut child = Command::new(crate::harness::stampd())
        .args(["demo", "--duration", "2", "--out"])
        .arg(&out_dir)
        .env_remove("NOTIFY_SOCKET")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("stampd demo did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    // A live line per second of wall time, naming the phase (a loaded machine may print
    // one fewer).
    let live: Vec<&str> = stdout.lines().filter(|l| l.contains("counts/s  overruns")).collect();
    assert!((2..=6).contains(&live.len()), "{stdout}");
    assert!(live.iter().any(|l| l.contains("smooth")), "{stdout}");
    assert!(live.iter().any(|l| l.contains("slow reversals")), "{stdout}");
    // Each phase's table, against the simulator's true angle.
    let smooth = phase(&stdout, "smooth:");
    let reversals = phase(&stdout, "slow reversals:");
    for p in [&smooth, &reversals] {
        assert!(p.cycles > 1000, "{} cycles scored\n{stdout}", p.cycles);
        assert!(
            p.count[0] > 0.25 && p.count[0] < 0.33,
            "count RMS {}: a count's error is uniform in ±0.5\n{stdout}",
            p.count[0]
        );
    }
    // Smooth motion: the fit is at least 100 times better than the count, and than a
    // finite difference in velocity.
    assert!(smooth.fit[0] * 100.0 < smooth.count[0], "{stdout}");
    assert!(smooth.fit[2] * 100.0 < smooth.count[2], "{stdout}");
    // Slow reversals, where stamps are scarce: still better, by less.
    assert!(reversals.fit[0] * 1.5 < reversals.count[0], "{stdout}");
    assert!(reversals.fit[2] * 3.0 < reversals.count[2], "{stdout}");
    assert!(reversals.fit[0] > smooth.fit[0] * 10.0, "{stdout}");
    // The ratios printed are the ratios of the RMS printed.
    let ratio = |fit: f64, other: f64, printed: &str| {
        let r = other / fit;
        let shown: f64 = printed.trim_end_matches('×').parse().unwrap();
        // The RMS are printed to three digits, a ratio from 10 on to a whole number.
        assert!((shown - r).abs() <= 0.02 * r + 0.5, "{printed} vs {r}\n{stdout}");
    };
    for p in [&smooth, &reversals] {
        ratio(p.fit[0], p.count[0], &p.better[0]);
        ratio(p.fit[2], p.count[2], &p.better[1]);
    }
    assert!(stdout.contains("wake-up latency (how late each cycle started): min"), "{stdout}");
    assert!(stdout.contains("overruns"), "{stdout}");
    assert!(stdout.contains("DAC at 0.000 V"), "{stdout}");
    // The plot of the traces: a 1400 × 1000 PNG.
    let png = plot_style::PngFacts::read(&out_dir.join("traces.png")).unwrap();
    assert!(png.is_plot(1400, 1000), "{png:?}");
    for colour in [plot_style::palette::FIT, plot_style::palette::COUNT] {
        assert!(png.pixels_of(colour) > 100, "{colour:?} missing: {png:?}");
    }
    // The daemon's own recording, with the truth the table was scored against.
    let truth = recording::Truth::read(&out_dir.join("daemon-recording")).unwrap();
    assert!(truth.cycles.len() > 2 * smooth.cycles, "{} truth rows", truth.cycles.len());
    // The recording, with the logger's cycles and edges. When channel 1 lost transitions
    // (an overrun on a loaded machine) the logger continues in `recording.1`, `.2`, ...
    let mut segments = vec![recording::Recording::read(&out_dir.join("recording")).unwrap()];
    for k in 1.. {
        let next = out_dir.join(format!("recording.{k}"));
        if !next.exists() {
            break;
        }
        segments.push(recording::Recording::read(&next).unwrap());
    }
    let cycles: usize = segments.iter().map(|r| r.cycles.len()).sum();
    assert!(cycles > 1000, "{cycles} cycles");
    assert!(segments.iter().any(|r| !r.edges.is_empty()));
    assert!(
        segments.iter().flat_map(|r| &r.cycles).any(|c| c.u.is_some_and(|u| u != 0.0)),
        "the controller drove the DAC"
    );
}
