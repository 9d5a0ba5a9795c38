//! The daemon's relay: the servo loop delivers each estimate to the same queues (the
//! controller's, the loggers' and the relay's) however many other clients subscribe; the
//! relay republishes every one, unchanged and in order, to the others, counts what they miss
//! and hands on the last estimate before the daemon closes.

use crate::common;

use std::time::Duration;

use common::{estimate, isolated, raw, relayed, within, woken};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcLimits};
use shm_schema::{Command, Units, COMMAND_ENABLE};

const LIMIT: Duration = Duration::from_secs(60);
const WAIT: Duration = Duration::from_secs(10);

fn controller() -> ClientRole {
    ClientRole { raw: false, controller: true }
}

fn logger() -> ClientRole {
    ClientRole { raw: true, controller: false }
}

fn drain(client: &mut ClientPorts) -> Vec<u64> {
    std::iter::from_fn(|| client.receive_estimate().unwrap()).map(|e| e.sequence).collect()
}

/// 0, 1, 4 and 16 clients besides the controller and a logger: each publish delivers to three
/// queues (the controller's, the logger's, the relay's), and every client still gets every
/// estimate.
#[test]
fn the_loop_delivers_to_the_same_queues_however_many_clients_subscribe() {
    within(LIMIT, || {
        let (mut config, _root) = isolated("queues");
        config.limits = IpcLimits { max_clients: 32, ..IpcLimits::default() };
        let mut daemon = DaemonPorts::new(&config).unwrap();
        assert_eq!(daemon.loop_estimate_queues(), 1, "the relay's");
        let mut ctl = ClientPorts::open(&config, controller()).unwrap();
        let mut logger = ClientPorts::open(&config, logger()).unwrap();
        let mut observers: Vec<ClientPorts> = Vec::new();
        let mut published = 0;
        for n in [0usize, 1, 4, 16] {
            while observers.len() < n {
                observers.push(ClientPorts::open(&config, ClientRole::default()).unwrap());
            }
            daemon.publish_estimate(&estimate(published)).unwrap();
            published += 1;
            assert_eq!(daemon.loop_estimate_queues(), 3, "{n} observers");
            assert_eq!(daemon.estimate_subscribers(), 2 + n);
            relayed(&daemon, published);
            assert_eq!(drain(&mut ctl), vec![published - 1]);
            assert_eq!(drain(&mut logger), vec![published - 1]);
            for o in &mut observers {
                assert_eq!(drain(o).last(), Some(&(published - 1)), "{n} observers");
            }
        }
        assert_eq!(daemon.relay_lost(), 0);
    });
}

/// A controller, an estimate logger behind the relay and a logger of raw snapshots (served
/// by the loop) over N cycles in lockstep: the daemon waits for each cycle's answer. The
/// loggers read only every `LAG` cycles (after the relay has handed them on), so the relay
/// and their queues are up to `LAG` behind; below the 4096 of their queues, nothing is lost,
/// whatever the threads' timing.
#[test]
fn a_logger_behind_the_relay_loses_nothing_over_n_cycles_in_lockstep() {
    const N: u64 = 10_000;
    const LAG: u64 = 1000;
    within(Duration::from_secs(300), || {
        let (config, _root) = isolated("lossless");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut ctl = ClientPorts::open(&config, controller()).unwrap();
        let mut behind = ClientPorts::open(&config, ClientRole::default()).unwrap();
        let mut logger = ClientPorts::open(&config, logger()).unwrap();
        let (mut relayed_seen, mut estimates, mut raws) = (Vec::new(), Vec::new(), Vec::new());
        let mut read_logger = |daemon: &DaemonPorts, published: u64| {
            relayed(daemon, published);
            while let Some(e) = behind.receive_estimate().unwrap() {
                assert_eq!(e, estimate(e.sequence), "payload unchanged");
                relayed_seen.push(e.sequence);
            }
            while let Some(e) = logger.receive_estimate().unwrap() {
                estimates.push(e.sequence);
            }
            while let Some(r) = logger.receive_raw().unwrap() {
                raws.push(r.sequence);
            }
        };
        for k in 0..N {
            daemon.publish_estimate(&estimate(k)).unwrap();
            daemon.publish_raw(&raw(k)).unwrap();
            assert!(woken(&mut ctl, WAIT));
            let answered = ctl.latest_estimate().unwrap().unwrap().sequence;
            let command = Command {
                sequence: k,
                cycle_answered: answered,
                volts: 0.0,
                flags: COMMAND_ENABLE,
                _reserved: 0,
            };
            ctl.send_command(&command).unwrap();
            // Lockstep: the daemon goes on with the answer to this cycle (the send put it in
            // the daemon's queue).
            assert_eq!(daemon.take_latest_command().map(|c| c.cycle_answered), Some(k));
            if (k + 1) % LAG == 0 {
                read_logger(&daemon, k + 1);
            }
        }
        read_logger(&daemon, N);
        assert_eq!(relayed_seen, (0..N).collect::<Vec<_>>());
        assert_eq!(estimates, (0..N).collect::<Vec<_>>());
        assert_eq!(raws, (0..N).collect::<Vec<_>>());
        assert_eq!(daemon.relay_lost(), 0);
        assert_eq!(daemon.relayed_estimates(), N);
    });
}

/// Estimates missing from what the relay receives (as when it falls more than its queue
/// behind: the oldest are dropped) are counted, and its clients see the same gap in
/// `sequence`: the recording's loss marks stay true.
#[test]
fn a_gap_the_relay_sees_is_counted_and_passed_on() {
    within(LIMIT, || {
        let (config, _root) = isolated("relay-gap");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut logger = ClientPorts::open(&config, ClientRole::default()).unwrap();
        let sent: Vec<u64> = (0..6).chain(10..16).collect();
        for &k in &sent {
            daemon.publish_estimate(&estimate(k)).unwrap();
        }
        relayed(&daemon, 16);
        assert_eq!(daemon.relay_lost(), 4);
        assert_eq!(daemon.relayed_estimates(), 12);
        assert_eq!(drain(&mut logger), sent);
    });
}

/// The daemon's last estimate (the stopping one) reaches the relay's clients: dropping the
/// ports lets the relay make a last pass first.
#[test]
fn the_relay_hands_on_the_last_estimate_before_the_daemon_closes() {
    within(LIMIT, || {
        let (config, _root) = isolated("relay-last");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut monitor = ClientPorts::open(&config, ClientRole::default()).unwrap();
        for k in 0..3 {
            daemon.publish_estimate(&estimate(k)).unwrap();
        }
        drop(daemon);
        assert_eq!(drain(&mut monitor), vec![0, 1, 2]);
    });
}

/// The units reach a client with its first estimate on both paths: the controller's (the
/// loop's units publisher) and the others' (the relay's).
#[test]
fn the_controller_and_a_monitor_have_the_units_with_their_first_estimate() {
    within(LIMIT, || {
        let (config, _root) = isolated("relay-units");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let units = Units::new("mm", 0.005, 1.0).unwrap();
        daemon.publish_units(&units).unwrap();
        daemon.publish_estimate(&estimate(0)).unwrap();
        let mut ctl = ClientPorts::open(&config, controller()).unwrap();
        let mut monitor = ClientPorts::open(&config, ClientRole::default()).unwrap();
        for client in [&mut ctl, &mut monitor] {
            // Listening from here on (nothing is pending: neither is connected yet).
            assert!(!client.try_estimate_event().unwrap());
        }
        daemon.publish_estimate(&estimate(1)).unwrap();
        for client in [&mut ctl, &mut monitor] {
            assert!(woken(client, WAIT));
            assert_eq!(client.latest_estimate().unwrap(), Some(estimate(1)));
            assert_eq!(client.latest_units().unwrap(), Some(units));
        }
    });
}
