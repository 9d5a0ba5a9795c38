//! The daemon's publish cost per cycle against the number of estimate subscribers (issue
//! 13.4): one estimate published and its event signalled, with 1, 4 and 16 clients
//! attached, the first of them the controller, the others served by the daemon's relay
//! thread. Only the publish (the servo loop's call) is timed; every client receives the
//! estimate between publishes (the relay's clients once the relay has passed it on), as
//! running clients do. Two groups:
//! `publish_estimate/waiting` clients block on the event each cycle (each client's
//! `wait_estimate_event`, as a controller or monitor blocked on it does), so each publish
//! signals every one of them; `publish_estimate/spinning` clients only poll the samples and
//! never listen, so the publish is the sample's delivery alone. Between two publishes of the
//! waiting group the thread sleeps briefly (not timed), as the servo loop does between
//! cycles, so that whatever the publish handed to another thread is done before the next.
//! Run it on one CPU (`taskset -c 1 chrt -f 80`, as the daemon runs its loop with the relay
//! on the same CPU): the relay thread inherits the bench thread's priority, and a client that
//! finds nothing yet yields the CPU to it (not timed), so the relay's pass runs between two
//! publishes, as it runs while the loop sleeps, without the CPU going idle in between.
//! `cargo bench -p ipc --bench publish`. Back to back on one CPU, the relay's pass and its
//! wake-up fall inside the timed publishes; `examples/cycle_cost.rs` measures the loop's own
//! cost at a real period, with the relay and the clients in the loop's idle time.

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig};
use shm_schema::EstimateSample;

/// How long a waiting client waits for its signal before the bench gives up.
const WAIT: Duration = Duration::from_secs(5);

fn isolated(mode: &str, n: usize) -> (IpcConfig, tempfile::TempDir) {
    // Short: iceoryx2 puts socket files under the root, and socket paths are limited.
    let root = tempfile::Builder::new()
        .prefix("sdb")
        .tempdir_in("/tmp")
        .expect("a temporary iceoryx2 root");
    let prefix = format!("stampd-bench/{}-{mode}-{n}", std::process::id());
    let mut config = IpcConfig::with_prefix(&prefix);
    config.root = Some(root.path().to_path_buf());
    (config, root)
}

/// `n` clients: the first the controller, the others observers.
fn clients(config: &IpcConfig, n: usize) -> Vec<ClientPorts> {
    (0..n)
        .map(|i| {
            let role = ClientRole { raw: false, controller: i == 0 };
            ClientPorts::open(config, role).expect("client ports")
        })
        .collect()
}

/// Every client receives `sequence`, the estimate just published (spinning on the sample,
/// or waiting for its signal first), then what is left of its queue.
fn drain(clients: &mut [ClientPorts], wait: bool, sequence: u64) {
    for client in clients {
        if wait {
            assert!(client.wait_estimate_event(WAIT).expect("wait"), "no signal within {WAIT:?}");
        }
        let start = Instant::now();
        loop {
            match client.receive_estimate().expect("receive") {
                Some(s) if s.sequence == sequence => break,
                Some(_) => {}
                None => {
                    assert!(start.elapsed() < WAIT, "estimate {sequence} not received");
                    std::thread::yield_now();
                }
            }
        }
        while client.receive_estimate().expect("receive").is_some() {}
    }
}

fn publish_cost(c: &mut Criterion) {
    let mut group = c.benchmark_group("publish_estimate");
    // The waiting group sleeps between publishes: keep its wall-clock time bounded.
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_millis(500));
    for (mode, wait) in [("waiting", true), ("spinning", false)] {
        for subscribers in [1usize, 4, 16] {
            let (config, _root) = isolated(mode, subscribers);
            let mut daemon = DaemonPorts::new(&config).expect("daemon ports");
            let mut clients = clients(&config, subscribers);
            daemon.update_connections().expect("connections");
            let mut sample = EstimateSample::default();
            // Every waiting client listens from here on (its first wait connects it).
            daemon.publish_estimate(&sample).expect("publish");
            drain(&mut clients, wait, sample.sequence);
            let id = BenchmarkId::new(mode, subscribers);
            group.bench_function(id, |b| {
                b.iter_custom(|iterations| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iterations {
                        sample.sequence += 1;
                        let start = Instant::now();
                        daemon.publish_estimate(&sample).expect("publish");
                        total += start.elapsed();
                        drain(&mut clients, wait, sample.sequence);
                        if wait {
                            std::thread::sleep(Duration::from_micros(1));
                        }
                    }
                    total
                });
            });
            drop(clients);
            drop(daemon);
        }
    }
    group.finish();
}

criterion_group!(benches, publish_cost);
criterion_main!(benches);
