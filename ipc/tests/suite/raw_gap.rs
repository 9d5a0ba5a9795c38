//! A logger that falls behind: the daemon never blocks, the logger keeps the contiguous run
//! it has and then sees a gap in `sequence`, never a silent drop. A controller that lags on
//! the estimate service loses the oldest estimates instead.

use crate::common;

use std::time::Duration;

use common::{estimate, raw, relayed, with_daemon_and_client, woken};
use ipc::{ClientPorts, ClientRole, IpcLimits};

const BUFFER: usize = 8;

fn logger_role() -> ClientRole {
    ClientRole { raw: true, controller: false }
}

fn drain_raw(logger: &mut ClientPorts) -> Vec<u64> {
    let mut seen = Vec::new();
    while let Some(r) = logger.receive_raw().unwrap() {
        assert_eq!(r, raw(r.sequence), "payload intact");
        seen.push(r.sequence);
    }
    seen
}

#[test]
fn a_slow_logger_sees_a_gap_and_the_daemon_never_blocks() {
    with_daemon_and_client(
        "gap",
        IpcLimits { raw_buffer: BUFFER, ..IpcLimits::default() },
        logger_role(),
        |config, mut daemon, mut slow| {
            let mut fast = ClientPorts::open(config, logger_role()).unwrap();

            // 100 cycles while the slow logger reads nothing: every publish succeeds at once
            // (a blocking publisher would hang here, and `within` would fail the test).
            let mut fast_seen = Vec::new();
            for seq in 0..100 {
                daemon.publish_raw(&raw(seq)).unwrap();
                fast_seen.extend(drain_raw(&mut fast));
            }
            // The logger that keeps up got everything, in order.
            assert_eq!(fast_seen, (0..100).collect::<Vec<_>>());

            // The slow one kept the first BUFFER, contiguous: the newest were discarded for it.
            assert_eq!(drain_raw(&mut slow), (0..BUFFER as u64).collect::<Vec<_>>());
            // Caught up, it receives again; the jump in sequence is the gap it reports.
            for seq in 100..103 {
                daemon.publish_raw(&raw(seq)).unwrap();
            }
            let after = drain_raw(&mut slow);
            assert_eq!(after, vec![100, 101, 102]);
            let gap = after[0] - (BUFFER as u64 - 1) - 1;
            assert_eq!(gap, 100 - BUFFER as u64, "samples the slow logger lost");
            assert_eq!(drain_raw(&mut fast), vec![100, 101, 102]);
        },
    );
}

#[test]
fn a_lagging_controller_loses_the_oldest_estimates() {
    with_daemon_and_client(
        "lag",
        IpcLimits { estimate_buffer: BUFFER, ..IpcLimits::default() },
        ClientRole::default(),
        |_config, mut daemon, mut client| {
            for seq in 0..50 {
                daemon.publish_estimate(&estimate(seq)).unwrap();
            }
            relayed(&daemon, 50);
            let mut seen = Vec::new();
            while let Some(e) = client.receive_estimate().unwrap() {
                seen.push(e.sequence);
            }
            // The newest BUFFER, in order: what a controller wants after a stall.
            assert_eq!(seen, (50 - BUFFER as u64..50).collect::<Vec<_>>());
        },
    );
}

#[test]
fn a_client_that_never_waits_on_the_event_does_not_block_the_daemon() {
    with_daemon_and_client(
        "deaf",
        IpcLimits::default(),
        ClientRole::default(),
        |_config, mut daemon, mut client| {
            // Far more notifications than a socket buffer holds: each notify must still return.
            for seq in 0..20_000 {
                daemon.publish_estimate(&estimate(seq)).unwrap();
            }
            relayed(&daemon, 20_000);
            // The pending signal is still there, and the newest estimate with it.
            assert!(woken(&mut client, Duration::from_secs(5)));
            assert_eq!(client.latest_estimate().unwrap(), Some(estimate(19_999)));
        },
    );
}
