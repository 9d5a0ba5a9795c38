//! No allocation per cycle: the client's receive side allocates nothing, a sent command
//! only iceoryx2 0.10's documented 48 bytes inside its loan. Measured with a counting
//! allocator against a daemon's ports in this process.

use std::time::Duration;

use ipc::DaemonPorts;
use shm_schema::{EstimateSample, Stats, COMMAND_ENABLE};
use stampd_client::{Client, ClientRole, IpcConfig, WaitMode};

// Counts per thread, so other test threads do not disturb the measurement.
fn counted<R>(f: impl FnOnce() -> R) -> (R, u64, u64) {
    let (r, tally) = testkit::measure(f);
    (r, tally.allocs, tally.bytes)
}

#[test]
fn receiving_allocates_nothing_and_a_command_only_the_loan() {
    let root = tempfile::tempdir().unwrap();
    let mut config = IpcConfig::with_prefix(&format!("stampd-test/alloc-{}", std::process::id()));
    config.root = Some(root.path().to_path_buf());
    let mut daemon = DaemonPorts::new(&config).unwrap();
    let role = ClientRole { raw: false, controller: true };
    let mut client = Client::open(config, role).unwrap();
    daemon.publish_stats(&Stats::ZERO).unwrap();
    // Warm up: the first receive and send set up connections.
    for cycle in 0..10 {
        let sample = EstimateSample { sequence: cycle, cycle, ..EstimateSample::default() };
        daemon.publish_estimate(&sample).unwrap();
        client.wait(Duration::from_secs(5), WaitMode::Event).unwrap();
        client.send_command(cycle, 0.0, COMMAND_ENABLE).unwrap();
        daemon.take_latest_command();
    }
    let mut sequence = 10;
    for cycle in 10..1010u64 {
        for mode in [WaitMode::Event, WaitMode::Spin] {
            let sample = EstimateSample { sequence, cycle, ..EstimateSample::default() };
            sequence += 1;
            daemon.publish_estimate(&sample).unwrap();
            let (got, n, bytes) = counted(|| client.wait(Duration::from_secs(5), mode));
            assert_eq!(got.unwrap().sequence, sample.sequence);
            assert_eq!((n, bytes), (0, 0), "wait ({mode:?}) allocated {n} times, {bytes} B");
        }
        let (_, n, bytes) = counted(|| client.latest().unwrap());
        assert_eq!((n, bytes), (0, 0), "latest allocated");
        let (_, n, bytes) = counted(|| client.stats().unwrap());
        assert_eq!((n, bytes), (0, 0), "stats allocated");
        let (sent, n, bytes) = counted(|| client.send_command(cycle, 0.5, COMMAND_ENABLE));
        sent.unwrap();
        assert!(n <= 1 && bytes <= 48, "send_command allocated {n} times, {bytes} B");
        daemon.take_latest_command();
    }
    assert_eq!(client.restarts(), 0);
    assert_eq!(client.skipped(), 0);
}
