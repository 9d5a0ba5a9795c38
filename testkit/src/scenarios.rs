//! The scenario files of `hw-sim/scenarios/`, for tests that run a simulated world.

use std::path::{Path, PathBuf};

/// The path of `hw-sim/scenarios/NAME.toml`. Tests load it with hw-sim's own loader, which
/// takes the overrides (`hw_sim::Scenario::load(&testkit::scenario("eccentricity"),
/// &["duration=0.5".into()])`, the same `key=value` as `hw-sim record --set`), or hand the
/// path to the daemon (`[device] scenario`), so the scenarios the users run are the ones
/// tested instead of copies written inline.
///
/// # Panics
/// When there is no such scenario, naming the directory.
#[allow(clippy::panic)]
pub fn scenario(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios");
    let path = dir.join(format!("{name}.toml"));
    if !path.is_file() {
        panic!("no scenario {name:?} in {}", dir.display());
    }
    path
}
