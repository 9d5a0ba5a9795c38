//! Finding `stampctl` for the demo: next to this executable (an install, or `cargo build`);
//! when this executable runs from a cargo target directory of a checkout, built there with
//! the same profile (`cargo test -p daemon` builds only the daemon's binaries), so that the
//! demo never runs a `stampctl` of another version; else on `PATH`.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context};

/// The `stampctl` the demo runs.
pub fn find_or_build() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("finding the stampd executable")?;
    let beside = exe.with_file_name("stampctl");
    if beside.is_file() {
        return Ok(beside);
    }
    let Some((workspace, release)) = checkout_of(&exe) else {
        if let Some(on_path) = on_path() {
            return Ok(on_path);
        }
        bail!(
            "stampctl is neither next to {} nor on PATH: install it beside stampd (the \
             package `client-lib`)",
            exe.display()
        );
    };
    eprintln!("stampd demo: building stampctl (cargo build -p client-lib --bin stampctl)");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut build = Command::new(cargo);
    build.current_dir(&workspace).args([
        "build",
        "--quiet",
        "-p",
        "client-lib",
        "--bin",
        "stampctl",
    ]);
    if release {
        build.arg("--release");
    }
    // The same target directory as this executable's, whatever CARGO_TARGET_DIR says.
    if let Some(target) = exe.parent().and_then(Path::parent) {
        build.arg("--target-dir").arg(target);
    }
    let status = build.status().context("running cargo to build stampctl")?;
    if !status.success() || !beside.is_file() {
        bail!("building stampctl failed ({status}); build it with `cargo build -p client-lib`");
    }
    Ok(beside)
}

/// `stampctl` on `PATH`.
fn on_path() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join("stampctl")).find(|p| p.is_file())
}

/// For `WS/target/{debug,release}/stampd` (or `.../deps/stampd-HASH`): the workspace `WS`
/// (its Cargo.toml holds `[workspace]`) and whether the profile is release.
fn checkout_of(exe: &Path) -> Option<(PathBuf, bool)> {
    let profile_dir = exe.parent()?;
    let profile = profile_dir.file_name()?.to_str()?;
    let release = match profile {
        "release" => true,
        "debug" => false,
        _ => return None,
    };
    let workspace = profile_dir.parent()?.parent()?;
    let manifest = std::fs::read_to_string(workspace.join("Cargo.toml")).ok()?;
    manifest.contains("[workspace]").then(|| (workspace.to_path_buf(), release))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkout_is_recognised_by_its_profile_and_workspace() {
        let ws = tempfile::tempdir().unwrap();
        std::fs::write(ws.path().join("Cargo.toml"), "[workspace]\n").unwrap();
        let exe = ws.path().join("target/release/stampd");
        assert_eq!(checkout_of(&exe), Some((ws.path().to_path_buf(), true)));
        let exe = ws.path().join("target/debug/stampd");
        assert_eq!(checkout_of(&exe), Some((ws.path().to_path_buf(), false)));
        assert_eq!(checkout_of(Path::new("/usr/bin/stampd")), None);
        std::fs::write(ws.path().join("Cargo.toml"), "[package]\n").unwrap();
        assert_eq!(checkout_of(&ws.path().join("target/debug/stampd")), None);
    }
}
