//! Child processes a test waits for, never longer than it says.

use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Waits for `child` (spawned with piped output) at most `timeout`; past it, kills it and
/// fails the test with its standard error, naming `what`.
///
/// # Panics
/// When the child outlives `timeout`, or waiting for it fails.
#[allow(clippy::panic, clippy::expect_used)]
pub fn wait_within(mut child: Child, timeout: Duration, what: &str) -> Output {
    let deadline = Instant::now() + timeout;
    while child.try_wait().expect("waiting for a child").is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let out = child.wait_with_output().expect("collecting a child's output");
            panic!(
                "{what} did not finish in {timeout:?}; stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().expect("collecting a child's output")
}

/// Fails the test unless the process that gave `out` exited successfully, showing its exit
/// status and standard error.
///
/// # Panics
/// When it did not.
#[track_caller]
#[allow(clippy::panic)]
pub fn assert_success(out: &Output) {
    if !out.status.success() {
        panic!("{}: {}", out.status, String::from_utf8_lossy(&out.stderr));
    }
}

/// Fails the test unless the process that gave `out` failed and its standard error holds
/// `needle`; gives that standard error, for more checks.
///
/// # Panics
/// When it succeeded or did not say `needle`.
#[track_caller]
#[allow(clippy::panic)]
pub fn assert_failure_says(out: &Output, needle: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if out.status.success() || !stderr.contains(needle) {
        panic!("expected a failure saying {needle:?}, got {}: {stderr}", out.status);
    }
    stderr
}

/// Calls `f` every 10 ms until it gives `Some`, for at most `timeout`; fails the test
/// naming `what` (what was awaited) when it never does.
///
/// # Panics
/// When `timeout` passes first.
#[track_caller]
#[allow(clippy::panic)]
pub fn poll<T>(timeout: Duration, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = f() {
            return v;
        }
        if Instant::now() > deadline {
            panic!("no {what} within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Runs `cmd` with its output piped, at most `timeout` (see [`wait_within`]).
///
/// # Panics
/// When it cannot be started or outlives `timeout`.
#[allow(clippy::expect_used)]
pub fn run_within(mut cmd: Command, timeout: Duration) -> Output {
    let shown = format!("{cmd:?}");
    let child = spawn_piped(&mut cmd);
    wait_within(child, timeout, &shown)
}

/// Starts `cmd` with its standard output and error piped (for [`wait_within`], or a test
/// that reads them).
///
/// # Panics
/// When it cannot be started.
#[allow(clippy::expect_used)]
pub fn spawn_piped(cmd: &mut Command) -> Child {
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("starting a child")
}
