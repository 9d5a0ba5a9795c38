//! Helpers shared by the `ipc_*` tests: isolated configurations, sample values, timeouts.

#![allow(dead_code)]

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig, IpcLimits};
use shm_schema::{EstimateSample, RawSnapshot, NO_CYCLE};

/// A configuration no other test shares: a unique prefix and a fresh iceoryx2 root, removed
/// when the returned directory drops (keep it alive for the test's length).
pub fn isolated(tag: &str) -> (IpcConfig, tempfile::TempDir) {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    // Short: iceoryx2 puts socket files under the root, and socket paths are limited.
    let root = tempfile::Builder::new().prefix("sd").tempdir_in("/tmp").unwrap();
    let mut config =
        IpcConfig::with_prefix(&format!("stampd-test/{tag}-{}-{n}", std::process::id()));
    config.root = Some(root.path().to_path_buf());
    (config, root)
}

/// An estimate whose fields all derive from `sequence`, to check what arrives.
pub fn estimate(sequence: u64) -> EstimateSample {
    EstimateSample {
        sequence,
        cycle: sequence + 1000,
        freeze_ticks: 20_000 * sequence,
        position: sequence as f64 * 0.25,
        velocity: -(sequence as f64),
        count: sequence as i64,
        command_cycle: NO_CYCLE,
        ..EstimateSample::default()
    }
}

/// A raw snapshot numbered `sequence`.
pub fn raw(sequence: u64) -> RawSnapshot {
    let mut r = RawSnapshot {
        sequence,
        cycle: sequence,
        freeze_ticks: 20_000 * sequence,
        ..RawSnapshot::default()
    };
    r.channels[0].count = sequence as i64;
    r.channels[0].pairs[4].stamp = sequence;
    r.adc_raw[3] = (sequence % 4096) as u16;
    r
}

/// Runs `f` on its own thread (iceoryx2 ports are created there) and fails the test if it
/// does not finish within `limit`: nothing here may hang.
pub fn within<F: FnOnce() + Send + 'static>(limit: Duration, f: F) {
    let (done, finished) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        f();
        let _ = done.send(());
    });
    match finished.recv_timeout(limit) {
        Ok(()) => handle.join().unwrap(),
        // The thread panicked: join to surface its message.
        Err(mpsc::RecvTimeoutError::Disconnected) => handle.join().unwrap(),
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("test body did not finish within {limit:?}"),
    }
}

/// Runs `f` [`within`] 30 s with a daemon's ports and then one client's of `role`, under a
/// fresh [`isolated`] configuration (tagged `tag`) with `limits`.
pub fn with_daemon_and_client<F>(tag: &'static str, limits: IpcLimits, role: ClientRole, f: F)
where
    F: FnOnce(&IpcConfig, DaemonPorts, ClientPorts) + Send + 'static,
{
    within(Duration::from_secs(30), move || {
        let (mut config, _root) = isolated(tag);
        config.limits = limits;
        let daemon = DaemonPorts::new(&config).unwrap();
        let client = ClientPorts::open(&config, role).unwrap();
        f(&config, daemon, client);
    });
}

/// Waits until the daemon's relay has handed `published` estimates on (republished or
/// counted lost) to the clients other than the controller: the relay runs on a thread of
/// its own, so they have them only then. Yields meanwhile; the test's [`within`] bounds it.
/// Whether `client`'s estimate event is signalled within `timeout`. A wait may return early
/// without a signal (iceoryx2's timed wait does, as `Client::wait` knows): it waits again
/// for what is left of the time.
pub fn woken(client: &mut ClientPorts, timeout: Duration) -> bool {
    let deadline = std::time::Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        if client.wait_estimate_event(left).unwrap() {
            return true;
        }
        if left.is_zero() {
            return false;
        }
    }
}

pub fn relayed(daemon: &DaemonPorts, published: u64) {
    while daemon.relayed_estimates() + daemon.relay_lost() < published {
        std::thread::yield_now();
    }
}
