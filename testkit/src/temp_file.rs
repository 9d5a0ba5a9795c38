//! A file a test writes for the code under test to read.

use std::path::PathBuf;

/// A file `name` holding `text` in a fresh temporary directory. The directory, and the file
/// with it, go when the returned [`tempfile::TempDir`] drops: keep it while the file is used
/// (other files may go beside it).
///
/// # Panics
/// When the directory or the file cannot be made.
#[allow(clippy::expect_used)]
pub fn temp_file(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("writing a temporary file");
    (dir, path)
}
