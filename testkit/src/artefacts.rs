//! Files cargo builds beside a test binary.

use std::path::PathBuf;

/// The path of `file` (a library a dependency builds, such as `libhw_sim.so`) in this test
/// binary's directory (`target/<profile>/deps/`) or the profile directory above it: cargo
/// builds a dependency's `cdylib` there before it runs the tests.
///
/// # Panics
/// When the file is in neither (the test's package does not depend on the one building it),
/// naming both places.
#[allow(clippy::panic, clippy::expect_used)]
pub fn beside_test_binary(file: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    let deps = exe.parent().expect("the test binary's directory");
    let candidates = [deps.to_path_buf(), deps.join("..")];
    candidates
        .iter()
        .map(|d| d.join(file))
        .find(|p| p.exists())
        .unwrap_or_else(|| {
            panic!("{file} not found in {candidates:?}: does this package (dev-)depend on the one that builds it?")
        })
}
