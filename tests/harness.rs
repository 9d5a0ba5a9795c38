//! The one harness of the system tests: the real `stampd` and `stampctl` binaries, each
//! test in its own [`Sandbox`] (iceoryx2 root, prefix and scratch directory, removed at the
//! end), every process killed when its handle drops, and every wait bounded.
//!
//! The binaries belong to other packages, so Cargo does not build them for this one:
//! [`binaries`] runs `cargo test --workspace --no-run` once per test run, in this test
//! binary's profile and target directory (a no-op after `cargo test --workspace`, which
//! built them already; what makes `cargo test -p system-tests` work on a clean clone).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use stampd_client::{Client, ClientError, ClientRole, IpcConfig};

/// The longest the build of the binaries may take (a cold build on a loaded 2-core machine).
const BUILD_TIMEOUT: Duration = Duration::from_secs(1800);

/// The workspace's root directory.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The client library's package directory (its examples and packaging files).
pub fn client_lib_dir() -> PathBuf {
    workspace().join("client-lib")
}

/// The target directory of this profile (`target/<profile>`), from the test binary's path
/// (`target/<profile>/deps/<test>`).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_path_buf()
}

/// Builds the workspace's binaries and libraries (once per test process) for this test's
/// profile, in this test's own target directory; returns the directory holding them.
///
/// The build is `cargo test --workspace --no-run`, the build of CI's `cargo test
/// --workspace` itself: after that it is a no-op, and it resolves the dependencies'
/// features exactly as that build did. A narrower build (`-p daemon -p client-lib`)
/// resolves them without the dev-dependencies' (criterion's), so it rebuilt the daemon, the
/// clients and their dependencies a second time, and overwrote `libstampd_client.rlib`,
/// whose file name carries no hash (client-lib is also a C library), under the feet of the
/// doc tests that run after this (error E0460).
pub fn binaries() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let profile = profile_dir();
        let name = profile.file_name().unwrap().to_string_lossy().into_owned();
        // `cargo test` builds into `debug/` by default, `--release` into `release/`, and
        // `--profile P` into `P/`.
        let profile_args: Vec<String> = match name.as_str() {
            "debug" => vec![],
            "release" => vec!["--release".into()],
            other => vec!["--profile".into(), other.into()],
        };
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(workspace())
            .args(["test", "--workspace", "--no-run", "--quiet"])
            .args(&profile_args)
            .arg("--target-dir")
            .arg(profile.parent().unwrap());
        let out = run(cmd, BUILD_TIMEOUT);
        assert!(
            out.status.success(),
            "building the workspace's binaries failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        profile
    })
}

/// `stamp-lab`, from the lab package, built for this profile.
pub fn stamp_lab() -> PathBuf {
    binaries().join("stamp-lab")
}

/// `stampd`, from the daemon package, built for this profile.
pub fn stampd() -> PathBuf {
    binaries().join("stampd")
}

/// `stampctl`, from the client-lib package, built for this profile.
pub fn stampctl() -> PathBuf {
    binaries().join("stampctl")
}

/// The directory holding the client library's artefact `file` (`libstampd_client.a` /
/// `.so`), built for this profile: `target/<profile>/deps`, where `cargo test` leaves a
/// library it builds as a dependency (only `cargo build` copies it up to
/// `target/<profile>`), or `target/<profile>` when its copy there is the newer one.
pub fn library_dir(file: &str) -> PathBuf {
    let top = binaries().to_path_buf();
    let deps = top.join("deps");
    let modified = |dir: &Path| std::fs::metadata(dir.join(file)).and_then(|m| m.modified()).ok();
    match (modified(&top), modified(&deps)) {
        (Some(t), Some(d)) if t > d => top,
        (_, Some(_)) => deps,
        (Some(_), None) => top,
        (None, None) => panic!("{file} is neither in {} nor in {}", top.display(), deps.display()),
    }
}

static NEXT: AtomicU32 = AtomicU32::new(0);

/// A private iceoryx2 root and prefix, and a scratch directory.
pub struct Sandbox {
    pub dir: tempfile::TempDir,
    pub prefix: String,
}

impl Sandbox {
    pub fn new(name: &str) -> Sandbox {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("iox")).unwrap();
        let n = NEXT.fetch_add(1, Ordering::SeqCst);
        let prefix = format!("stampd-test/{name}-{}-{n}", std::process::id());
        Sandbox { dir, prefix }
    }

    pub fn root(&self) -> PathBuf {
        self.dir.path().join("iox")
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    pub fn ipc(&self) -> IpcConfig {
        let mut c = IpcConfig::with_prefix(&self.prefix);
        c.root = Some(self.root());
        c
    }

    /// `--prefix P --root R` for stampctl.
    pub fn connect_args(&self) -> Vec<String> {
        vec![
            "--prefix".into(),
            self.prefix.clone(),
            "--root".into(),
            self.root().display().to_string(),
        ]
    }

    /// Writes a daemon configuration: `extra` TOML sections plus this sandbox's `[ipc]`.
    pub fn config(&self, name: &str, extra: &str) -> PathBuf {
        let path = self.path(name);
        let text = format!(
            "{extra}\n[ipc]\nprefix = \"{}\"\nroot = \"{}\"\n",
            self.prefix,
            self.root().display()
        );
        std::fs::write(&path, text).unwrap();
        path
    }

    /// A daemon configuration `stampd.toml` of the default sim backend at `rate_hz`, with
    /// statistics every `stats_every` cycles.
    pub fn loop_config(&self, rate_hz: f64, stats_every: u32) -> PathBuf {
        self.config(
            "stampd.toml",
            &format!("[loop]\nrate_hz = {rate_hz:?}\nstats_every = {stats_every}\n"),
        )
    }

    /// A daemon configuration of the simulated motor ([`motor_scenario`](Self::motor_scenario))
    /// on the virtual backend at 1 kHz in lockstep with the controller: each cycle waits up
    /// to `sync_timeout_ms` for its answer, so a closed loop does not depend on how fast
    /// this machine is. `extra` follows the `[loop]` keys (bare keys are `[loop]`'s).
    pub fn lockstep_motor_config(&self, sync_timeout_ms: u32, extra: &str) -> PathBuf {
        let scenario = self.motor_scenario();
        self.config(
            "stampd.toml",
            &format!(
                "[device]\nbackend = \"virtual\"\nscenario = \"{}\"\n[loop]\nrate_hz = 1000.0\nsync = true\nsync_timeout_ms = {sync_timeout_ms}\n{extra}",
                scenario.display()
            ),
        )
    }

    /// A simulated DC motor driven from the DAC (100-line encoder on the motor, 5000-line
    /// reference on the load): `hw-sim/scenarios/motor-step.toml`, whose `[command]` and
    /// `servo_hz` the daemon does not use (it drives the DAC itself).
    pub fn motor_scenario(&self) -> PathBuf {
        testkit::scenario("motor-step")
    }
}

/// `stampctl pid`'s gains for the harness's motor ([`Sandbox::motor_scenario`]).
pub const MOTOR_GAINS: [&str; 6] = ["--kp", "0.01", "--ki", "0.07", "--kd", "0.0004"];

/// `stampctl pid`'s options for a step of `amplitude` at 0.1 s in a 1.5 s run, settled over
/// its last 0.5 s, reported as JSON; `more` (gains, `--absolute`, `--in-units`) follows.
pub fn pid_step_args<'a>(amplitude: &'a str, more: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "--profile",
        "step",
        "--amplitude",
        amplitude,
        "--at",
        "0.1",
        "--duration",
        "1.5",
        "--settle-window",
        "0.5",
        "--json",
    ];
    args.extend(more);
    args
}

/// A running `stampd`, killed when dropped. Its stdout and stderr go to files in the
/// sandbox.
pub struct Daemon {
    pub child: Child,
    pub stderr: PathBuf,
    pub stdout: PathBuf,
}

impl Daemon {
    /// Starts `stampd -c config --no-rt` and waits (at most 30 s) until a client can open
    /// its services.
    pub fn start(sandbox: &Sandbox, config: &Path) -> Daemon {
        Daemon::spawn(sandbox, config, &["--no-rt"])
    }

    /// Starts `stampd -c config` with real-time scheduling where this user may have it
    /// (best effort otherwise), and waits like [`Daemon::start`].
    pub fn start_rt(sandbox: &Sandbox, config: &Path) -> Daemon {
        Daemon::spawn(sandbox, config, &[])
    }

    fn spawn(sandbox: &Sandbox, config: &Path, args: &[&str]) -> Daemon {
        let n = NEXT.fetch_add(1, Ordering::SeqCst);
        let stderr = sandbox.path(&format!("stampd-{n}.err"));
        let stdout = sandbox.path(&format!("stampd-{n}.out"));
        let child = Command::new(stampd())
            .arg("-c")
            .arg(config)
            .args(args)
            .stdout(std::fs::File::create(&stdout).unwrap())
            .stderr(std::fs::File::create(&stderr).unwrap())
            .spawn()
            .unwrap();
        let mut d = Daemon { child, stderr, stdout };
        d.wait_ready(sandbox);
        d
    }

    fn wait_ready(&mut self, sandbox: &Sandbox) {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            match Client::open(sandbox.ipc(), ClientRole::default()) {
                Ok(_) => return,
                Err(ClientError::NoDaemon { .. }) => (),
                Err(e) => panic!("opening the daemon's services: {e}"),
            }
            if let Some(status) = self.child.try_wait().unwrap() {
                panic!("stampd exited early ({status}): {}", self.log());
            }
            assert!(Instant::now() < deadline, "stampd did not come up in 30 s: {}", self.log());
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// `kill -9`, and reaps it.
    pub fn kill9(&mut self) {
        // SAFETY: signalling our own child.
        unsafe { libc::kill(self.pid(), libc::SIGKILL) };
        let _ = self.child.wait();
    }

    /// [`stop`](Self::stop), checks that it exited with success, and returns its stdout.
    pub fn stop_with_output(&mut self) -> String {
        self.stop();
        let status = self.child.wait().unwrap();
        assert!(status.success(), "stampd exited with {status}: {}", self.log());
        std::fs::read_to_string(&self.stdout).unwrap_or_default()
    }

    /// SIGTERM, then at most 10 s for it to exit.
    pub fn stop(&mut self) {
        // SAFETY: signalling our own child.
        unsafe { libc::kill(self.pid(), libc::SIGTERM) };
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if self.child.try_wait().unwrap().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.kill9();
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            self.stop();
        }
    }
}

/// A spawned client, killed and reaped when dropped: a test that fails midway leaves no
/// process behind.
pub struct Reaped(pub Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Runs `cmd` to completion, killed after `timeout` (then the test fails).
pub fn run(cmd: Command, timeout: Duration) -> Output {
    testkit::run_within(cmd, timeout)
}

/// `stampctl ARGS` with the sandbox's prefix and root after the subcommand.
pub fn stampctl_cmd(sandbox: &Sandbox, sub: &str, args: &[&str]) -> Command {
    let mut cmd = Command::new(stampctl());
    cmd.arg(sub).args(sandbox.connect_args()).args(args);
    cmd
}

/// The last line of stdout parsed as JSON, after checking the run succeeded.
pub fn json_output(out: &Output) -> serde_json::Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "failed ({}): stdout {stdout}\nstderr {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {stdout}"))
}

/// Waits for a spawned child (stdout and stderr piped) at most `timeout`.
pub fn wait_output(mut child: Child, timeout: Duration) -> Output {
    let deadline = Instant::now() + timeout;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("the process did not exit within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Waits until `path` exists (something `child` creates once it runs), at most `timeout`;
/// fails if the child exits first. A wait on what the child did, not on how fast it did it.
pub fn wait_for_path(child: &mut Child, path: &Path, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while !path.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the process exited ({status}) before {} existed", path.display());
        }
        assert!(Instant::now() < deadline, "{} did not appear within {timeout:?}", path.display());
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Runs `stampctl log` (`--rate 1000`, `--gone-after 2`, `--json`) into `sb.path("rec")` on
/// scripted cycles, (estimate, raw snapshot) each, published back to back with the daemon's
/// own ports; returns the recording directory and the logger's output.
///
/// Unpaced: the logger's buffers hold every cycle (checked), so nothing depends on how fast
/// it runs. The rate is given: a stats sample sent before the logger connected may never
/// reach it. The ports stay until the logger has created the recording (on its first
/// snapshot): a daemon gone before that is "no stampd".
pub fn log_scripted(
    sb: &Sandbox,
    cycles: impl IntoIterator<Item = (shm_schema::EstimateSample, shm_schema::RawSnapshot)>,
) -> (PathBuf, Output) {
    let cycles: Vec<_> = cycles.into_iter().collect();
    let limits = sb.ipc().limits;
    assert!(cycles.len() <= limits.raw_buffer.min(limits.estimate_buffer));
    let mut daemon = ipc::DaemonPorts::new(&sb.ipc()).unwrap();
    let stats = shm_schema::Stats { rate_hz: 1000.0, ..shm_schema::Stats::ZERO };
    let dir = sb.path("rec");
    let dir_arg = dir.display().to_string();
    let args = ["--out", &dir_arg, "--gone-after", "2", "--rate", "1000", "--json"];
    let mut logger = stampctl_cmd(sb, "log", &args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_logger(&mut daemon, &stats);
    for (estimate, raw) in &cycles {
        daemon.publish_estimate(estimate).unwrap();
        daemon.publish_raw(raw).unwrap();
    }
    wait_for_path(&mut logger, &dir, Duration::from_secs(60));
    drop(daemon);
    (dir, wait_output(logger, Duration::from_secs(60)))
}

/// Publishes `stats` (as a daemon does, every so often: a logger takes the servo rate from
/// them) until a logger subscribed to both the raw snapshots and the estimates, at most 30 s.
/// Estimates published before the estimate subscription would be missing from the recording.
pub fn wait_for_logger(daemon: &mut ipc::DaemonPorts, stats: &shm_schema::Stats) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while daemon.raw_subscribers() == 0 || daemon.estimate_subscribers() == 0 {
        daemon.publish_stats(stats).unwrap();
        assert!(Instant::now() < deadline, "the logger did not subscribe in 30 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    daemon.publish_stats(stats).unwrap();
}
