//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use recording::RecordingError;

pub const META: &str = r#"format = "stampd-recording/1"
clock_hz = 20000000.0
servo_hz = 1000.0
[ch1]
counts_per_rev = 400
[ch2]
counts_per_rev = 20000
[source]
kind = "hw-sim"
"#;

pub const CYCLES: &str = "cycle,t,ch1\n0,100,0\n1,200,1\n";
pub const EDGES: &str = "t,ch,count\n50,1,1\n60,1,0\n150,1,1\n";

/// Writes a recording from raw texts into `tmp/rec`; `None` leaves a file out.
pub fn raw(
    tmp: &Path,
    meta: Option<&str>,
    cycles: Option<&str>,
    edges: Option<&str>,
) -> std::io::Result<PathBuf> {
    let dir = tmp.join("rec");
    std::fs::create_dir_all(&dir)?;
    for (name, text) in [("meta.toml", meta), ("cycles.csv", cycles), ("edges.csv", edges)] {
        if let Some(text) = text {
            std::fs::write(dir.join(name), text)?;
        }
    }
    Ok(dir)
}

/// Asserts that `err` names `file` (last path component) and `line`, in the value and the message.
pub fn assert_at(err: &RecordingError, file: &str, line: Option<u64>) {
    assert_eq!(err.path().file_name().and_then(|f| f.to_str()), Some(file), "wrong file in {err}");
    assert_eq!(err.line(), line, "wrong line in {err}");
    let msg = err.to_string();
    let want = match line {
        Some(l) => format!("{file}:{l}:"),
        None => format!("{file}:"),
    };
    assert!(msg.contains(&want), "{msg:?} does not contain {want:?}");
}
