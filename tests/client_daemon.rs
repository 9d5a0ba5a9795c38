//! The Rust client against the real `stampd` (sim backend): waiting in both modes, latest,
//! stats, commands tagged with their cycle, one controller at a time, and a daemon that is
//! killed and started again.

use std::time::{Duration, Instant};

use crate::harness::{Daemon, Sandbox};
use shm_schema::{COMMAND_ENABLE, NO_CYCLE};
use stampd_client::{Client, ClientError, ClientRole, WaitMode};

const SIM_1KHZ: &str = "[loop]\nrate_hz = 1000.0\nstats_every = 50\n";

const CONTROLLER: ClientRole = ClientRole { raw: false, controller: true };

#[test]
fn waits_in_both_modes_and_reads_latest_and_stats() {
    let sb = Sandbox::new("wait");
    let _d = Daemon::start(&sb, &sb.config("stampd.toml", SIM_1KHZ));
    let mut c = Client::open(sb.ipc(), ClientRole::default()).unwrap();
    let mut previous = None;
    for mode in [WaitMode::Event, WaitMode::Spin, WaitMode::Event] {
        for _ in 0..20 {
            let s = c.wait(Duration::from_secs(5), mode).unwrap();
            if let Some(p) = previous {
                assert!(s.sequence > p, "wait returns only newer estimates");
            }
            previous = Some(s.sequence);
        }
    }
    let latest = c.latest().unwrap().unwrap();
    assert!(latest.sequence >= previous.unwrap());
    let stats = testkit::poll(Duration::from_secs(10), "statistics", || c.stats().unwrap());
    assert_eq!(stats.rate_hz, 1000.0);
    assert!(stats.estimate_subscribers >= 1);
    assert_eq!(c.restarts(), 0);
}

#[test]
fn a_command_comes_back_with_the_cycle_it_answered_and_a_second_controller_is_refused() {
    let sb = Sandbox::new("command");
    let _d = Daemon::start(&sb, &sb.config("stampd.toml", SIM_1KHZ));
    let mut c = Client::open(sb.ipc(), CONTROLLER).unwrap();
    assert!(c.is_controller());
    match Client::open(sb.ipc(), CONTROLLER) {
        Err(ClientError::ControllerBusy { .. }) => (),
        other => panic!("a second controller must be refused, got {other:?}"),
    }
    let mut answered = Vec::new();
    let mut reported = Vec::new();
    for _ in 0..200 {
        let s = c.wait(Duration::from_secs(5), WaitMode::Event).unwrap();
        if s.command_cycle != NO_CYCLE {
            reported.push((s.command_cycle, s.command_volts));
        }
        c.send_command(s.cycle, 0.125, COMMAND_ENABLE).unwrap();
        answered.push(s.cycle);
    }
    assert_eq!(c.commands_sent(), 200);
    let ours: Vec<_> = reported.iter().filter(|(k, _)| answered.contains(k)).collect();
    assert!(ours.len() > 100, "most commands are reported back: {}", ours.len());
    assert!(ours.iter().all(|(_, v)| *v == 0.125), "{ours:?}");
    // Without the role, sending is refused.
    let mut plain = Client::open(sb.ipc(), ClientRole::default()).unwrap();
    assert_eq!(plain.send_command(0, 0.0, 0), Err(ClientError::NotController));
}

#[test]
fn a_killed_daemon_is_gone_and_a_new_one_is_found_again() {
    let sb = Sandbox::new("restart");
    let config = sb.config("stampd.toml", SIM_1KHZ);
    let mut d = Daemon::start(&sb, &config);
    let mut c = Client::open(sb.ipc(), CONTROLLER).unwrap();
    c.wait(Duration::from_secs(5), WaitMode::Event).unwrap();
    d.kill9();
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match c.wait(Duration::from_millis(200), WaitMode::Event) {
            Err(ClientError::DaemonGone) => break,
            Ok(_) | Err(ClientError::Timeout) => (),
            Err(e) => panic!("{e}"),
        }
        assert!(Instant::now() < deadline, "the killed daemon was not noticed in 20 s");
    }
    assert!(!c.daemon_present());
    match c.reconnect() {
        Err(ClientError::NoDaemon { .. }) => (),
        other => panic!("no daemon runs now: {other:?}"),
    }
    let _d2 = Daemon::start(&sb, &config);
    let deadline = Instant::now() + Duration::from_secs(20);
    while let Err(e) = c.reconnect() {
        assert!(Instant::now() < deadline, "no reconnect in 20 s: {e}");
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(c.is_controller(), "the controller role is taken back");
    assert_eq!(c.restarts(), 0);
    let after = c.wait(Duration::from_secs(5), WaitMode::Event).unwrap();
    assert_eq!(c.restarts(), 1, "the new daemon's samples count as a restart");
    c.send_command(after.cycle, 0.0, COMMAND_ENABLE).unwrap();
}

#[test]
fn no_daemon_is_a_clear_error() {
    let sb = Sandbox::new("none");
    match Client::open(sb.ipc(), ClientRole::default()) {
        Err(e @ ClientError::NoDaemon { .. }) => {
            assert!(e.to_string().contains(&sb.prefix), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_new_controller_gets_its_first_estimate_at_once_in_lockstep_mode() {
    // Also: every estimate a new controller receives is answered, from the first (its
    // command publisher is attached before it subscribes; the other order failed here 4
    // runs in 30 under load, NO_CONTROLLER at the first answer).
    let sb = Sandbox::new("lockstep");
    // The daemon waits up to 10 s for each answer; a controller that did not receive the
    // estimate to answer would time out after 2 s here.
    let config = sb.lockstep_motor_config(10000, "");
    let _d = Daemon::start(&sb, &config);
    let mut c = Client::open(sb.ipc(), CONTROLLER).unwrap();
    let mut previous: Option<u64> = None;
    for _ in 0..100 {
        let s = c.wait(Duration::from_secs(2), WaitMode::Event).unwrap();
        if let Some(p) = previous {
            // Lockstep: every estimate applied the answer to the one before.
            assert_eq!(s.cycle, p + 1);
            // The flags say which rule held the answer back (no controller, watchdog,
            // device error) when it was not applied.
            assert_eq!(s.command_cycle, p, "cycle {}: flags {:#x}", s.cycle, s.flags);
        }
        c.send_command(s.cycle, 0.01, COMMAND_ENABLE).unwrap();
        previous = Some(s.cycle);
    }
}
