//! What the IPC hot path allocates in steady state, measured with a counting global
//! allocator. The numbers asserted here are the ones documented in `daemon::ipc` ("Allocation
//! per cycle"): a regression in iceoryx2 or in our code fails this test.

use crate::common;

use std::time::Duration;

use common::{estimate, isolated, raw, relayed, within};
use ipc::{ClientPorts, ClientRole, DaemonPorts};
use shm_schema::{Command, Stats, COMMAND_ENABLE};
use testkit::{measure, Tally};

// Counts per thread: each test measures only its own thread, so the tests of this file may
// run in parallel (they used to share global counters).
/// The documented bound: one 48-byte allocation (and its free) per sample sent, inside
/// iceoryx2's `loan_uninit` (the `Rc` of the sample's shared state). Receiving, notifying,
/// draining commands and reading the connection counts allocate nothing.
const ALLOCS_PER_SEND: u64 = 1;
const BYTES_PER_SEND: u64 = 48;

#[derive(Default, Debug)]
struct Totals {
    estimate: Tally,
    raw: Tally,
    stats: Tally,
    take_command: Tally,
    counts: Tally,
    client_receive: Tally,
    client_wait: Tally,
    client_send: Tally,
}

fn one_cycle(
    k: u64,
    daemon: &mut DaemonPorts,
    controller: &mut ClientPorts,
    logger: &mut ClientPorts,
    totals: &mut Totals,
) {
    let (r, t) = measure(|| daemon.take_latest_command());
    if k > 0 {
        assert_eq!(r.map(|c| c.cycle_answered), Some(k - 1), "the previous cycle's command");
    }
    totals.take_command += t;
    let (r, t) = measure(|| daemon.publish_estimate(&estimate(k)));
    r.unwrap();
    totals.estimate += t;
    let (r, t) = measure(|| daemon.publish_raw(&raw(k)));
    r.unwrap();
    totals.raw += t;
    if k.is_multiple_of(10) {
        let stats = Stats { sequence: k / 10, cycles: k, ..Stats::ZERO };
        let (r, t) = measure(|| daemon.publish_stats(&stats));
        r.unwrap();
        totals.stats += t;
    }
    let (n, t) =
        measure(|| daemon.controllers() + daemon.estimate_subscribers() + daemon.raw_subscribers());
    assert_eq!(n, 1 + 2 + 1);
    totals.counts += t;

    let (woke, t) = measure(|| controller.wait_estimate_event(Duration::from_secs(10)));
    assert!(woke.unwrap());
    totals.client_wait += t;
    relayed(daemon, k + 1);
    let (got, t) = measure(|| {
        let e = controller.receive_estimate().unwrap();
        let r = logger.receive_raw().unwrap();
        let l = logger.latest_estimate().unwrap();
        let s = logger.latest_stats().unwrap();
        (e, r, l, s)
    });
    assert_eq!(got.0, Some(estimate(k)));
    assert_eq!(got.1, Some(raw(k)));
    assert_eq!(got.2, Some(estimate(k)));
    assert_eq!(got.3.is_some(), k.is_multiple_of(10));
    totals.client_receive += t;
    let command =
        Command { sequence: k, cycle_answered: k, volts: 0.1, flags: COMMAND_ENABLE, _reserved: 0 };
    let (r, t) = measure(|| controller.send_command(&command));
    r.unwrap();
    totals.client_send += t;
}

#[test]
fn steady_state_allocation_is_what_the_docs_say() {
    within(Duration::from_secs(120), || {
        let (config, _root) = isolated("alloc");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let controller_role = ClientRole { raw: false, controller: true };
        let logger_role = ClientRole { raw: true, controller: false };
        let mut controller = ClientPorts::open(&config, controller_role).unwrap();
        let mut logger = ClientPorts::open(&config, logger_role).unwrap();

        // Warm up: connections are made lazily on the first sends and receives.
        let mut warm = Totals::default();
        for k in 0..200 {
            one_cycle(k, &mut daemon, &mut controller, &mut logger, &mut warm);
        }
        const N: u64 = 2000;
        let mut t = Totals::default();
        for k in 200..200 + N {
            one_cycle(k, &mut daemon, &mut controller, &mut logger, &mut t);
        }
        eprintln!("steady state over {N} cycles: {t:#?}");

        // Sends: exactly the documented allocation each, freed again.
        let sends = [(t.estimate, N), (t.raw, N), (t.stats, N / 10), (t.client_send, N)];
        for (tally, count) in sends {
            assert!(tally.allocs <= ALLOCS_PER_SEND * count, "{tally:?} over {count} sends");
            assert!(tally.bytes <= BYTES_PER_SEND * count, "{tally:?} over {count} sends");
            assert_eq!(tally.frees, tally.allocs, "every loan's allocation is freed");
        }
        // Everything else: nothing.
        for (what, tally) in [
            ("take_latest_command", t.take_command),
            ("connection counts", t.counts),
            ("client wait", t.client_wait),
            ("client receive", t.client_receive),
        ] {
            assert_eq!(tally, Tally::default(), "{what} allocated");
        }
    });
}

/// The alternatives to `loan_uninit` + `send` that iceoryx2 0.10 offers for a fixed-size
/// payload allocate the same: `send_copy` loans internally, `loan` too. So there is no
/// non-allocating send path to switch to; this test keeps that finding checked.
#[test]
fn every_iceoryx2_send_path_allocates_one_rc_per_sample() {
    use iceoryx2::prelude::{ipc, NodeBuilder, ServiceName, SignalHandlingMode};

    within(Duration::from_secs(60), || {
        let (config, _root) = isolated("paths");
        let iox = config.iceoryx_config().unwrap();
        let node = NodeBuilder::new()
            .config(&iox)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let name = ServiceName::new(&format!("{}/paths", config.prefix)).unwrap();
        let service = node.service_builder(&name).publish_subscribe::<u64>().create().unwrap();
        let publisher = service.publisher_builder().create().unwrap();
        let subscriber = service.subscriber_builder().create().unwrap();
        let drain = || while let Ok(Some(_)) = subscriber.receive() {};
        for k in 0..100u64 {
            publisher.send_copy(k).unwrap();
            drain();
        }
        const N: u64 = 500;
        let mut paths = [Tally::default(); 3];
        for k in 0..N {
            let (r, t) = measure(|| publisher.send_copy(k));
            r.unwrap();
            paths[0] += t;
            let (r, t) = measure(|| publisher.loan_uninit().map(|s| s.write_payload(k).send()));
            r.unwrap().unwrap();
            paths[1] += t;
            let (r, t) = measure(|| {
                publisher.loan().map(|mut s| {
                    *s.payload_mut() = k;
                    s.send()
                })
            });
            r.unwrap().unwrap();
            paths[2] += t;
            let ((), t) = measure(drain);
            assert_eq!(t, Tally::default(), "receiving allocated");
        }
        eprintln!("send_copy, loan_uninit, loan over {N} sends: {paths:?}");
        for tally in paths {
            assert_eq!(tally.allocs, ALLOCS_PER_SEND * N, "{tally:?}");
            assert_eq!(tally.bytes, BYTES_PER_SEND * N, "{tally:?}");
            assert_eq!(tally.frees, tally.allocs);
        }
    });
}
