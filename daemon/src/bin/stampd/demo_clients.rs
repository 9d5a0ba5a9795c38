//! The demo's clients and files: its output directory, the `stampctl` processes it starts
//! and waits for, and its own view of the daemon (the live line).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use daemon::Config;
use ipc::{ClientPorts, ClientRole, IpcConfig};
use shm_schema::{FLAG_DEVICE_ERROR, FLAG_STOPPING};

use crate::demo::Phase;
use crate::demo_score::Window;

/// The demo's directory and files.
pub(crate) struct Files {
    pub(crate) dir: PathBuf,
}

impl Files {
    /// The directory `out`, or a new one under the system's temporary directory; it must
    /// not exist yet.
    pub(crate) fn new(out: Option<&Path>) -> anyhow::Result<Files> {
        let dir = match out {
            Some(d) => d.to_path_buf(),
            None => {
                let stamp = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs())
                    .unwrap_or(0);
                std::env::temp_dir().join(format!("stampd-demo-{}-{stamp}", std::process::id()))
            }
        };
        if dir.exists() {
            bail!("{} already exists; the demo writes a new directory", dir.display());
        }
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let dir = std::path::absolute(&dir).context("demo directory")?;
        Ok(Files { dir })
    }

    /// `stampctl log`'s recording.
    pub(crate) fn logged(&self) -> PathBuf {
        self.dir.join("recording")
    }

    /// The daemon's own recording, with the simulator's truth beside it.
    pub(crate) fn daemon_recording(&self) -> PathBuf {
        self.dir.join("daemon-recording")
    }

    pub(crate) fn plot(&self) -> PathBuf {
        self.dir.join("traces.png")
    }

    /// A client's standard output and error.
    pub(crate) fn output(&self, name: &str) -> anyhow::Result<(Stdio, Stdio)> {
        let path = self.dir.join(format!("{name}.txt"));
        let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok((f.try_clone()?.into(), f.into()))
    }
}

/// Runs `stampctl SUB` against the demo's daemon, its output into `NAME.txt`.
pub(crate) fn spawn_stampctl(
    ctl: &Path,
    config: &Config,
    files: &Files,
    name: &str,
    args: &[&str],
) -> anyhow::Result<Child> {
    let (out, err) = files.output(name)?;
    Command::new(ctl)
        .args(args)
        .args(["--prefix", &config.ipc.prefix, "--ipc-root", &config.ipc.root])
        .args(["--connect-timeout", "10"])
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .with_context(|| format!("starting {} {}", ctl.display(), args[0]))
}

/// Waits for a client to end; a failure names its output file.
pub(crate) fn wait_child(
    mut child: Child,
    name: &str,
    files: &Files,
    timeout: Duration,
) -> anyhow::Result<()> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            if !status.success() {
                bail!(
                    "{name} failed ({status}); its output is in {}",
                    files.dir.join(format!("{name}.txt")).display()
                );
            }
            return Ok(());
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            bail!("{name} did not exit within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The demo's view of the daemon: the newest estimate, a live line per second.
pub(crate) struct Monitor {
    ports: ClientPorts,
    cycle: u64,
    position: f64,
    velocity: f64,
    start: Instant,
    next_line: f64,
}

impl Monitor {
    /// Connects to the demo's daemon, waiting up to 10 s for it to come up.
    pub(crate) fn connect(config: &Config) -> anyhow::Result<Monitor> {
        let mut ipc = IpcConfig::with_prefix(&config.ipc.prefix);
        ipc.root = Some(PathBuf::from(&config.ipc.root));
        let start = Instant::now();
        let ports = loop {
            match ClientPorts::open(&ipc, ClientRole::default()) {
                Ok(p) => break p,
                Err(e) if start.elapsed() > Duration::from_secs(10) => {
                    return Err(e).context("the demo's daemon did not come up");
                }
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        Ok(Monitor {
            ports,
            cycle: 0,
            position: 0.0,
            velocity: 0.0,
            start: Instant::now(),
            next_line: 1.0,
        })
    }

    /// Takes the new estimates; prints the live line when a second has passed.
    fn poll(&mut self, phase: &str) -> anyhow::Result<()> {
        while let Some(e) = self.ports.receive_estimate()? {
            if e.flags & (FLAG_STOPPING | FLAG_DEVICE_ERROR) == 0 {
                self.cycle = e.cycle;
                self.position = e.position;
                self.velocity = e.velocity;
            }
        }
        let now = self.start.elapsed().as_secs_f64();
        if now >= self.next_line {
            self.next_line += 1.0;
            let overruns = self.ports.latest_stats()?.map_or(0, |s| s.overruns);
            println!(
                "{now:>3.0} s  {phase:<14}  cycle {:>6}  position {:>9.2} counts  velocity {:>8.1} counts/s  overruns {overruns}",
                self.cycle, self.position, self.velocity
            );
        }
        Ok(())
    }

    /// Runs one phase's controller to its end; returns the cycles it controlled.
    pub(crate) fn phase(
        &mut self,
        phase: &Phase,
        child: Child,
        name: &str,
        files: &Files,
        seconds: f64,
    ) -> anyhow::Result<Window> {
        self.poll(phase.name)?;
        let first = self.cycle;
        let mut child = Some(child);
        let timeout = Duration::from_secs_f64(seconds + 30.0);
        let started = Instant::now();
        while let Some(mut c) = child.take() {
            if c.try_wait()?.is_some() || started.elapsed() > timeout {
                wait_child(c, name, files, Duration::ZERO)?;
                break;
            }
            child = Some(c);
            self.poll(phase.name)?;
            std::thread::sleep(Duration::from_millis(5));
        }
        self.poll(phase.name)?;
        Ok(Window { name: phase.name, motion: phase.motion, first, last: self.cycle })
    }
}

/// The controller's SCHED_FIFO priority: below the daemon's loop (80), above builds. Best
/// effort, as the daemon's own: without the right to it the controller runs, later.
const CONTROLLER_PRIORITY: i32 = 70;

/// Gives the controller process real-time priority when this user may (root, or an
/// `rtprio` limit): a controller that misses its cycles trips the daemon's watchdog and
/// jerks the motor, which is the controller's fault, not the estimate's.
pub(crate) fn controller_priority(child: &Child) {
    let param = libc::sched_param { sched_priority: CONTROLLER_PRIORITY };
    // SAFETY: `param` is a valid sched_param; the call reads it and changes only the
    // scheduling of the child process it names.
    let _ =
        unsafe { libc::sched_setscheduler(child.id() as libc::pid_t, libc::SCHED_FIFO, &param) };
}
