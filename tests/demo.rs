//! `stampd demo`: runs with no configuration and no root, prints live lines and the final
//! table, and leaves a recording behind.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn number_after(line: &str, label: &str) -> f64 {
    let rest = line
        .split(label)
        .nth(1)
        .unwrap_or_else(|| panic!("{label} in {line}"));
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn the_demo_runs_reports_and_leaves_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("demo");
    let mut child = Command::new(crate::harness::stampd())
        .args(["demo", "--seconds", "2", "--out"])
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
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A live line per second of wall time (a loaded machine may print one fewer).
    let live = stdout
        .lines()
        .filter(|l| l.contains("error vs reference"))
        .count();
    assert!((1..=3).contains(&live), "{stdout}");
    // The table: the fit beats the plain count against the reference encoder.
    let fit = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("time-stamp fit"))
        .unwrap();
    let count = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("plain count"))
        .unwrap();
    let fit_rms = number_after(fit, "time-stamp fit");
    let count_rms = number_after(count, "plain count");
    assert!(
        count_rms > 0.2 && count_rms < 0.4,
        "{count_rms}: a count's error is uniform in ±0.5"
    );
    assert!(
        fit_rms < 0.6 * count_rms,
        "fit {fit_rms} vs count {count_rms}"
    );
    assert!(stdout.contains("wake-up latency: min"), "{stdout}");
    assert!(stdout.contains("overruns"), "{stdout}");
    assert!(stdout.contains("DAC at 0.000 V"), "{stdout}");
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
        segments
            .iter()
            .flat_map(|r| &r.cycles)
            .any(|c| c.u.is_some_and(|u| u != 0.0)),
        "the controller drove the DAC"
    );
}
