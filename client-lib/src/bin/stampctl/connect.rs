//! Finding the daemon: the options every subcommand shares.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use shm_schema::DEFAULT_PREFIX;
use stampd_client::{Client, ClientError, ClientRole, IpcConfig};

/// Where the daemon is.
#[derive(Debug, Clone, clap::Args)]
pub struct Connect {
    /// The daemon's service prefix (its `ipc.prefix`).
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// The daemon's iceoryx2 root path (its `ipc.root`; default: iceoryx2's). The same
    /// option as `stampd --ipc-root`; `--root` is its old name.
    #[arg(long = "ipc-root", alias = "root", value_name = "DIR")]
    pub root: Option<PathBuf>,
    /// How long to wait for the daemon to appear, seconds.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub connect_timeout: f64,
}

impl Connect {
    /// The IPC configuration.
    pub fn ipc(&self) -> IpcConfig {
        let mut config = IpcConfig::with_prefix(&self.prefix);
        config.root = self.root.clone();
        config
    }

    /// Opens a client, retrying while no daemon runs until the connect timeout.
    pub fn open(&self, role: ClientRole) -> anyhow::Result<Client> {
        let timeout = seconds("--connect-timeout", self.connect_timeout)?;
        let deadline = Instant::now() + timeout;
        loop {
            match Client::open(self.ipc(), role) {
                Ok(client) => return Ok(client),
                Err(ClientError::NoDaemon { .. }) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(50));
                }
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("connecting to stampd on `{}`", self.prefix))
                }
            }
        }
    }
}

/// The daemon's servo rate, from its statistics (history 1: the last ones come at once);
/// after 5 s without them an error ending in `remedy` (what the caller's user can do).
pub fn daemon_rate(client: &mut Client, remedy: &str) -> anyhow::Result<f64> {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(stats) = client.stats()? {
            if stats.rate_hz > 0.0 {
                return Ok(stats.rate_hz);
            }
        }
        if Instant::now() > deadline {
            anyhow::bail!("the daemon published no statistics within 5 s{remedy}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A duration argument in seconds, checked.
pub fn seconds(name: &str, value: f64) -> anyhow::Result<Duration> {
    if !(value.is_finite() && value >= 0.0) {
        anyhow::bail!("{name}: {value} is not a duration in seconds (finite, >= 0)");
    }
    Ok(Duration::from_secs_f64(value))
}

/// The host's `CLOCK_MONOTONIC` now, ns: the daemon's `*_ns` times are on this clock.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec as u64) * 1_000_000_000 + ts.tv_nsec as u64
}
