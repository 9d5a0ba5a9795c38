//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use recording::{
    CycleColumns, DroppedRow, Meta, ReadMode, Recording, RecordingError, RecordingWriter,
};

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

/// Reads, in `mode`, the recording of [`META`] with these `cycles` and `edges` texts (written
/// into a temporary directory, removed after).
pub fn read_with(
    cycles: &str,
    edges: &str,
    mode: ReadMode,
) -> Result<(Recording, Vec<DroppedRow>), RecordingError> {
    let tmp = tempfile::tempdir().unwrap();
    Recording::read_with(&raw(tmp.path(), Some(META), Some(cycles), Some(edges)).unwrap(), mode)
}

/// [`read_with`], strictly.
pub fn read(cycles: &str, edges: &str) -> Result<Recording, RecordingError> {
    read_with(cycles, edges, ReadMode::Strict).map(|(rec, _)| rec)
}

/// A writer of the new recording `tmp/rec` with `meta` and `columns`, and that directory.
pub fn writer_in(tmp: &Path, meta: &Meta, columns: CycleColumns) -> (PathBuf, RecordingWriter) {
    let dir = tmp.join("rec");
    let w = RecordingWriter::create(&dir, meta, columns).unwrap();
    (dir, w)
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
