//! The daemon's publish cost per cycle against the number of estimate subscribers (issue
//! 13.4): one estimate published and its event signalled, with 1, 4 and 16 clients
//! attached. Only the publish is timed; the clients drain their buffers between publishes,
//! as running controllers do. Two groups: `publish_estimate/waiting` clients consume the
//! event each cycle (as clients blocked on it do), so each publish signals every one of
//! them; `publish_estimate/spinning` clients only poll the samples, so the event stays
//! signalled and the publish is the sample's delivery alone. `cargo bench -p ipc --bench
//! publish`.

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig};
use shm_schema::EstimateSample;

fn isolated(n: usize) -> (IpcConfig, tempfile::TempDir) {
    // Short: iceoryx2 puts socket files under the root, and socket paths are limited.
    let root = tempfile::Builder::new()
        .prefix("sdb")
        .tempdir_in("/tmp")
        .expect("a temporary iceoryx2 root");
    let mut config = IpcConfig::with_prefix(&format!("stampd-bench/{}-{n}", std::process::id()));
    config.root = Some(root.path().to_path_buf());
    (config, root)
}

fn publish_cost(c: &mut Criterion) {
    let mut group = c.benchmark_group("publish_estimate");
    for (mode, consume_event) in [("waiting", true), ("spinning", false)] {
        for subscribers in [1usize, 4, 16] {
            let (config, _root) = isolated(subscribers);
            let mut daemon = DaemonPorts::new(&config).expect("daemon ports");
            let mut clients: Vec<ClientPorts> = (0..subscribers)
                .map(|_| ClientPorts::open(&config, ClientRole::default()).expect("client ports"))
                .collect();
            daemon.update_connections().expect("connections");
            let mut sample = EstimateSample::default();
            let id = BenchmarkId::new(mode, subscribers);
            group.bench_function(id, |b| {
                b.iter_custom(|iterations| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iterations {
                        sample.sequence += 1;
                        let start = Instant::now();
                        daemon.publish_estimate(&sample).expect("publish");
                        total += start.elapsed();
                        for client in &mut clients {
                            while client.receive_estimate().expect("receive").is_some() {}
                            if consume_event {
                                let _ = client.try_estimate_event();
                            }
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
