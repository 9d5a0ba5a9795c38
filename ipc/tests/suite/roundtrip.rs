//! Daemon ports to client ports and back: every sample arrives, in order; the event wakes
//! a waiting client; commands reach the daemon, newest kept.

use crate::common;

use std::time::Duration;

use common::{estimate, isolated, raw, relayed, with_daemon_and_client, within, woken};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcError, IpcLimits, IpcSetupError};
use shm_schema::{Command, Stats, COMMAND_ENABLE};

const LIMIT: Duration = Duration::from_secs(30);

#[test]
fn a_client_receives_every_estimate_in_order() {
    with_daemon_and_client(
        "order",
        IpcLimits::default(),
        ClientRole::default(),
        |_config, mut daemon, mut client| {
            assert_eq!(daemon.estimate_subscribers(), 1);
            let mut expected = 0u64;
            // In bursts smaller than the client's buffer, as a client that keeps up sees them.
            for burst in 0..50u64 {
                for k in 0..10 {
                    daemon.publish_estimate(&estimate(burst * 10 + k)).unwrap();
                }
                relayed(&daemon, burst * 10 + 10);
                while let Some(sample) = client.receive_estimate().unwrap() {
                    assert_eq!(sample, estimate(expected));
                    expected += 1;
                }
            }
            assert_eq!(expected, 500);
        },
    );
}

#[test]
fn the_event_wakes_a_waiting_client() {
    with_daemon_and_client(
        "event",
        IpcLimits::default(),
        ClientRole::default(),
        |_config, mut daemon, mut client| {
            assert!(!client.try_estimate_event().unwrap(), "no estimate yet");
            for seq in 0..20 {
                daemon.publish_estimate(&estimate(seq)).unwrap();
                assert!(woken(&mut client, Duration::from_secs(10)));
                assert_eq!(client.receive_estimate().unwrap(), Some(estimate(seq)));
                assert_eq!(client.receive_estimate().unwrap(), None);
            }
            // Nothing published: the wait times out, it does not hang or fire.
            assert!(!client.wait_estimate_event(Duration::from_millis(20)).unwrap());
        },
    );
}

#[test]
fn a_finished_estimate_is_sent_as_its_finish_left_it() {
    with_daemon_and_client(
        "finish",
        IpcLimits::default(),
        ClientRole::default(),
        |_config, mut daemon, mut client| {
            let sent = daemon
                .publish_estimate_finished(&estimate(7), |s| {
                    assert_eq!(s.sequence, 7, "the copy is made before finish");
                    s.publish_ns = 123_456;
                })
                .unwrap();
            let mut expected = estimate(7);
            expected.publish_ns = 123_456;
            assert_eq!(sent, expected);
            relayed(&daemon, 1);
            assert_eq!(client.receive_estimate().unwrap(), Some(expected));
        },
    );
}

#[test]
fn only_clients_that_wait_on_the_event_are_signalled() {
    // Two clients that poll and one that waits: the daemon's notifier has one listener to
    // signal each cycle, and the pollers still get every estimate.
    within(LIMIT, || {
        let (config, _root) = isolated("listeners");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut pollers: Vec<ClientPorts> =
            (0..2).map(|_| ClientPorts::open(&config, ClientRole::default()).unwrap()).collect();
        let mut waiter = ClientPorts::open(&config, ClientRole::default()).unwrap();
        assert_eq!(daemon.estimate_subscribers(), 3);
        assert_eq!(daemon.estimate_listeners(), 0, "nobody has waited yet");
        // Its first wait connects; an estimate already pending returns at once.
        daemon.publish_estimate(&estimate(0)).unwrap();
        assert!(woken(&mut waiter, Duration::from_secs(10)));
        assert!(waiter.listens());
        assert_eq!(daemon.estimate_listeners(), 1);
        assert_eq!(waiter.receive_estimate().unwrap(), Some(estimate(0)));
        for seq in 1..20 {
            daemon.publish_estimate(&estimate(seq)).unwrap();
            // Its first wait may have returned on the pending sample with the relay's signal
            // still to come: a later wait can wake on that one, before this estimate is in.
            relayed(&daemon, seq + 1);
            assert!(woken(&mut waiter, Duration::from_secs(10)));
            assert_eq!(waiter.receive_estimate().unwrap(), Some(estimate(seq)));
        }
        relayed(&daemon, 20);
        for p in &mut pollers {
            let got: Vec<u64> =
                std::iter::from_fn(|| p.receive_estimate().unwrap()).map(|e| e.sequence).collect();
            assert_eq!(got, (0..20).collect::<Vec<_>>());
            assert!(!p.listens());
        }
        assert_eq!(daemon.estimate_listeners(), 1);
    });
}

#[test]
fn the_loop_signals_only_the_controller_and_the_relay_thread_the_others() {
    // A controller and 15 other clients, all blocked on the event: each publish signals one
    // listener on the caller's thread (the controller's), and every client is woken.
    within(LIMIT, || {
        let (config, _root) = isolated("waker");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let controller_role = ClientRole { raw: false, controller: true };
        let mut controller = ClientPorts::open(&config, controller_role).unwrap();
        let mut observers: Vec<ClientPorts> =
            (0..15).map(|_| ClientPorts::open(&config, ClientRole::default()).unwrap()).collect();
        // The first wait of each connects it (returning at once: an estimate is pending).
        daemon.publish_estimate(&estimate(0)).unwrap();
        relayed(&daemon, 1);
        for client in std::iter::once(&mut controller).chain(observers.iter_mut()) {
            assert!(woken(client, Duration::from_secs(10)));
            assert_eq!(client.receive_estimate().unwrap(), Some(estimate(0)));
        }
        assert_eq!(daemon.controller_listeners(), 1, "the controller listens to its own event");
        assert_eq!(daemon.estimate_listeners(), 16);
        for seq in 1..20 {
            daemon.publish_estimate(&estimate(seq)).unwrap();
            assert_eq!(daemon.signalled_inline(), 1, "publish {seq} signalled only the controller");
            // A client may hold a signal from before (its first wait returned on the pending
            // sample): with the relay on a thread of its own, its estimate may not be there
            // yet when that signal wakes it; once relayed it is.
            relayed(&daemon, seq + 1);
            for client in std::iter::once(&mut controller).chain(observers.iter_mut()) {
                assert!(woken(client, Duration::from_secs(10)), "{seq}");
                assert_eq!(client.receive_estimate().unwrap(), Some(estimate(seq)));
            }
        }
        assert_eq!(daemon.observer_notify_failures(), 0);
    });
}

#[test]
fn raw_stats_and_a_late_client_gets_history() {
    within(LIMIT, || {
        let (config, _root) = isolated("raw");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut logger =
            ClientPorts::open(&config, ClientRole { raw: true, controller: false }).unwrap();
        assert_eq!(daemon.raw_subscribers(), 1);
        for seq in 0..100 {
            daemon.publish_raw(&raw(seq)).unwrap();
        }
        for seq in 0..100 {
            assert_eq!(logger.receive_raw().unwrap(), Some(raw(seq)));
        }
        assert_eq!(logger.receive_raw().unwrap(), None);

        let stats =
            Stats { sequence: 7, cycles: 7000, wake_latency_histogram: [3; 64], ..Stats::ZERO };
        daemon.publish_stats(&stats).unwrap();
        daemon.publish_estimate(&estimate(0)).unwrap();
        daemon.publish_estimate(&estimate(1)).unwrap();
        relayed(&daemon, 2);
        assert_eq!(logger.latest_stats().unwrap(), Some(stats));
        assert_eq!(logger.latest_estimate().unwrap(), Some(estimate(1)));

        // A client that connects later gets the previous estimate (history) along with the
        // next one: the daemon's publisher delivers history when it next sends.
        let mut late = ClientPorts::open(&config, ClientRole::default()).unwrap();
        daemon.publish_estimate(&estimate(2)).unwrap();
        relayed(&daemon, 3);
        assert_eq!(late.receive_estimate().unwrap(), Some(estimate(1)));
        assert_eq!(late.receive_estimate().unwrap(), Some(estimate(2)));
        assert_eq!(late.receive_estimate().unwrap(), None);
        daemon.publish_raw(&raw(100)).unwrap();
        // ... and no raw snapshots: it did not ask for them.
        assert_eq!(late.receive_raw().unwrap(), None);
    });
}

#[test]
fn commands_reach_the_daemon_newest_kept() {
    within(LIMIT, || {
        let (config, _root) = isolated("cmd");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        assert!(!daemon.controller_attached());
        assert_eq!(daemon.take_latest_command(), None);
        // A client without the controller role cannot command.
        let mut monitor = ClientPorts::open(&config, ClientRole::default()).unwrap();
        assert!(!monitor.is_controller());
        let refused = monitor.send_command(&Command::default());
        assert_eq!(refused, Err(IpcError::NotController));
        let mut controller =
            ClientPorts::open(&config, ClientRole { raw: false, controller: true }).unwrap();
        assert!(controller.is_controller());
        assert!(daemon.controller_attached());
        assert_eq!(daemon.controllers(), 1);
        for seq in 0..3u64 {
            let command = Command {
                sequence: seq,
                cycle_answered: 100 + seq,
                volts: seq as f64 - 1.5,
                flags: COMMAND_ENABLE,
                _reserved: 0,
            };
            controller.send_command(&command).unwrap();
        }
        let newest = daemon.take_latest_command().unwrap();
        assert_eq!(newest.sequence, 2);
        assert_eq!(newest.cycle_answered, 102);
        assert_eq!(newest.volts, 0.5);
        assert_eq!(daemon.take_latest_command(), None, "drained");
        assert_eq!(daemon.receive_errors(), 0);
        drop(controller);
        assert!(!daemon.controller_attached());
    });
}

#[test]
fn a_second_daemon_on_the_same_prefix_is_refused() {
    within(LIMIT, || {
        let (config, _root) = isolated("twice");
        let _first = DaemonPorts::new(&config).unwrap();
        let err = DaemonPorts::new(&config).unwrap_err();
        assert!(matches!(err, IpcSetupError::AlreadyRunning { .. }), "{err}");
        assert!(err.to_string().contains(&config.prefix), "{err}");
    });
}

#[test]
fn a_client_without_a_daemon_is_told_so() {
    within(LIMIT, || {
        let (config, _root) = isolated("nodaemon");
        let err = ClientPorts::open(&config, ClientRole::default()).unwrap_err();
        assert!(matches!(err, IpcSetupError::NoDaemon { .. }), "{err}");
        assert!(err.to_string().contains("estimate"), "{err}");
    });
}

#[test]
fn a_restarted_daemon_serves_its_old_clients() {
    with_daemon_and_client(
        "restart",
        IpcLimits::default(),
        ClientRole::default(),
        |config, daemon, mut client| {
            assert!(client.daemon_present());
            drop(daemon);
            assert!(!client.daemon_present());
            // The client still holds the services open; the new daemon opens them.
            let mut daemon = DaemonPorts::new(config).unwrap();
            assert!(client.daemon_present());
            daemon.publish_estimate(&estimate(0)).unwrap();
            assert!(woken(&mut client, Duration::from_secs(10)));
            assert_eq!(client.latest_estimate().unwrap(), Some(estimate(0)));
        },
    );
}

/// The daemon decides the relay thread's scheduling: the setup it passes runs on the relay
/// thread (`stampd-relay`), before `with_waker_setup` returns.
#[test]
fn the_waker_setup_runs_on_the_relay_thread_before_the_ports_are_returned() {
    within(LIMIT, || {
        let (config, _root) = isolated("waker-setup");
        let (ran_on, seen) = std::sync::mpsc::channel();
        let setup = Box::new(move || {
            let _ = ran_on.send(std::thread::current().name().map(str::to_string));
        });
        let _daemon = DaemonPorts::with_waker_setup(&config, setup).unwrap();
        assert_eq!(seen.try_recv(), Ok(Some("stampd-relay".to_string())));
    });
}

/// A controller answers the newest estimate only: its queue holds the newest
/// `CONTROLLER_ESTIMATE_BUFFER` (a shorter push for the loop, the spinning path's p50
/// 0.07-0.41 µs less in iceoryx2_floor), while a monitor or logger keeps all 4096.
#[test]
fn a_controller_queues_only_the_newest_estimates_and_a_monitor_every_one() {
    within(LIMIT, || {
        let (config, _root) = isolated("ctl-buffer");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let controller = ClientRole { raw: false, controller: true };
        let mut ctl = ClientPorts::open(&config, controller).unwrap();
        let mut monitor = ClientPorts::open(&config, ClientRole::default()).unwrap();
        for k in 0..10 {
            daemon.publish_estimate(&estimate(k)).unwrap();
        }
        relayed(&daemon, 10);
        let drain = |c: &mut ClientPorts| -> Vec<u64> {
            std::iter::from_fn(|| c.receive_estimate().unwrap()).map(|s| s.sequence).collect()
        };
        let newest: Vec<u64> = (10 - ipc::CONTROLLER_ESTIMATE_BUFFER as u64..10).collect();
        assert_eq!(drain(&mut ctl), newest);
        assert_eq!(drain(&mut monitor), (0..10).collect::<Vec<u64>>());
    });
}
