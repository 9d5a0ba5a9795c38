//! Degenerate recordings (a clock that does not advance, an absurd servo rate, NaN values)
//! and a huge bad row: `stamp-lab` refuses them with the reason and a short message, never
//! NaN statistics and never the whole row.

use std::path::{Path, PathBuf};
use std::process::Command;

const META: &str = "format = \"stampd-recording/1\"\nclock_hz = 20000000.0\nservo_hz = 1000.0\n\
                    [ch1]\ncounts_per_rev = 400\n[ch2]\ncounts_per_rev = 20000\n[source]\nkind = \"stampd\"\n";

fn recording(dir: &Path, meta: &str, cycles: &str) -> PathBuf {
    let rec = dir.join("rec");
    std::fs::create_dir_all(&rec).unwrap();
    std::fs::write(rec.join("meta.toml"), meta).unwrap();
    std::fs::write(rec.join("cycles.csv"), cycles).unwrap();
    std::fs::write(rec.join("edges.csv"), "t,ch,count\n").unwrap();
    rec
}

/// `stamp-lab diagnose REC` must fail; its stderr.
fn refused(rec: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_stamp-lab"))
        .arg("diagnose")
        .arg(rec)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "accepted; stdout:\n{}", String::from_utf8_lossy(&out.stdout));
    assert!(!stderr.contains("panicked") && !stderr.contains("NaN"), "{stderr}");
    assert!(stderr.len() < 2048, "{} bytes of stderr:\n{stderr}", stderr.len());
    stderr
}

fn cycles(rows: impl Iterator<Item = String>) -> String {
    let mut text = String::from("cycle,t,ch1,ch2,u,x_est,v_est,a_est,flags\n");
    for r in rows {
        text.push_str(&r);
        text.push('\n');
    }
    text
}

#[test]
fn a_clock_that_does_not_advance_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let rows = (0..50).map(|i| format!("{i},1000,{i},{},0,{i},0,0,0", i * 50));
    let e = refused(&recording(tmp.path(), META, &cycles(rows)));
    assert!(e.contains("does not advance"), "{e}");
}

#[test]
fn an_absurd_servo_rate_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let meta = META.replace("servo_hz = 1000.0", "servo_hz = 5e-324");
    let rows = (0..50).map(|i| format!("{i},{},{i},{},0,{i},0,0,0", i * 20_000, i * 50));
    let e = refused(&recording(tmp.path(), &meta, &cycles(rows)));
    assert!(e.contains("servo_hz") && e.contains("plausible"), "{e}");
}

#[test]
fn a_nan_estimate_is_refused_with_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let rows = (0..50).map(|i| {
        let x = if i == 7 { "NaN".to_string() } else { i.to_string() };
        format!("{i},{},{i},{},0,{x},0,0,0", i * 20_000, i * 50)
    });
    let e = refused(&recording(tmp.path(), META, &cycles(rows)));
    assert!(e.contains("cycles.csv:9") && e.contains("not a finite"), "{e}");
}

#[test]
fn a_huge_bad_row_is_quoted_as_a_short_excerpt() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rows: Vec<String> =
        (0..10).map(|i| format!("{i},{},{i},{},0,{i},0,0,0", i * 20_000, i * 50)).collect();
    rows[5] = format!("5,100000,{},250,0,5,0,0,0", "9".repeat(8 << 20));
    let e = refused(&recording(tmp.path(), META, &cycles(rows.into_iter())));
    assert!(e.contains("cycles.csv:7") && e.contains("bytes)"), "{e}");
}

/// A user's error reads as stampd's and stampctl's: one line `stamp-lab: what: why`, exit
/// status 1, no "Error:"/"Caused by:" list and no backtrace even with RUST_BACKTRACE set.
#[test]
fn errors_read_stamp_lab_what_why_on_one_line_without_a_backtrace() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("no-such-recording");
    let out = Command::new(env!("CARGO_BIN_EXE_stamp-lab"))
        .arg("diagnose")
        .arg(&missing)
        .env("RUST_BACKTRACE", "1")
        .env("RUST_LIB_BACKTRACE", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    let line = lines[0];
    assert!(line.starts_with(&format!("stamp-lab: recording {}: ", missing.display())), "{line}");
    for noise in ["Error:", "Caused by", "backtrace", "panicked"] {
        assert!(!line.contains(noise), "{line}");
    }
}
