//! The names of the files of a recording and of the truth beside it.

use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};

/// `meta.toml`: what the numbers mean (written first).
pub const META_FILE: &str = "meta.toml";
/// `cycles.csv`: one row per servo cycle.
pub const CYCLES_FILE: &str = "cycles.csv";
/// `edges.csv`: one row per stored transition.
pub const EDGES_FILE: &str = "edges.csv";

/// Where a simulator's truth for a recording lives: beside it, never inside.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TruthPaths {
    /// `REC.truth.csv`: true angles at each cycle's freeze.
    pub cycles: PathBuf,
    /// `REC.truth-edges.csv`: true angle at each stored transition.
    pub edges: PathBuf,
}

/// The truth files for recording directory `rec_dir`: `REC.truth.csv` and `REC.truth-edges.csv`
/// next to the directory `REC` (trailing separators ignored; `.` and `..` are resolved against
/// the current directory so that the files still land beside the recording).
pub fn truth_paths(rec_dir: &Path) -> TruthPaths {
    let base = named(rec_dir);
    let with = |suffix: &str| {
        let mut s: OsString = base.clone().into_os_string();
        s.push(suffix);
        PathBuf::from(s)
    };
    TruthPaths { cycles: with(".truth.csv"), edges: with(".truth-edges.csv") }
}

/// `rec_dir` with a last component that is a name (not `.`, `..` or a root), if one can be had.
fn named(rec_dir: &Path) -> PathBuf {
    if rec_dir.file_name().is_some() && !ends_in_dot(rec_dir) {
        return rec_dir.components().collect();
    }
    let Ok(absolute) = std::path::absolute(rec_dir) else {
        return rec_dir.to_path_buf();
    };
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

fn ends_in_dot(p: &Path) -> bool {
    matches!(p.components().next_back(), Some(Component::CurDir | Component::ParentDir))
}
