//! The real `stampd` with real clients over iceoryx2: a subscriber receives every cycle in
//! order; `kill -9` of the controller brings the DAC to 0 V within the watchdog window, the
//! daemon carries on, and a new controller attaches. Timeouts everywhere.

use std::process::Stdio;
use std::time::{Duration, Instant};

use daemon::{
    EstimateSample, FLAG_RT_NOT_OBTAINED, FLAG_STOPPING, FLAG_WATCHDOG_TRIPPED, NO_CYCLE,
};
use ipc::{ClientPorts, ClientRole};

use crate::harness::{stampctl_cmd, Daemon, Reaped, Sandbox};

const TIMEOUT: Duration = Duration::from_secs(60);
/// The default watchdog timeout at 1 kHz, in cycles: `output.watchdog_ms` (20 ms), longer
/// than `output.watchdog_cycles` (3).
const WATCHDOG_CYCLES: u64 = 20;

/// Opens `role`'s ports on the sandbox's daemon, waiting at most `TIMEOUT`.
fn client(sandbox: &Sandbox, role: ClientRole) -> ClientPorts {
    let start = Instant::now();
    loop {
        match ClientPorts::open(&sandbox.ipc(), role) {
            Ok(p) => return p,
            Err(e) if start.elapsed() > TIMEOUT => panic!("no daemon: {e}"),
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// `stampctl pid` with a small fixed gain: a controller that keeps sending non-zero
/// commands on the daemon's default world (a prescribed motion that ignores the DAC), its
/// supervisor's bounds out of the way so that only the test ends it.
fn controller(sandbox: &Sandbox) -> Reaped {
    let mut cmd = stampctl_cmd(sandbox, "pid", &["--kp", "1e-4", "--ki", "0", "--kd", "0"]);
    cmd.args(["--max-error", "1e12", "--max-saturated", "1e6", "--duration", "600"]);
    Reaped(cmd.stdout(Stdio::null()).spawn().unwrap())
}

/// The daemon of the default configuration, without real-time scheduling.
fn start(sandbox: &Sandbox) -> Daemon {
    Daemon::start(sandbox, &sandbox.config("stampd.toml", ""))
}

/// The cycle that took the newest fresh command, judged from consecutive samples: a cycle
/// that takes a fresh command shows the cycle it answered in its own sample, a held command
/// keeps it, so the fresh one is where `command_cycle` changes to a cycle answered.
#[derive(Default)]
struct FreshCommand {
    previous: Option<EstimateSample>,
    /// The cycle that took the newest fresh command; `None` while unknown (no change seen
    /// from a received predecessor, or samples lost since).
    at: Option<u64>,
}

impl FreshCommand {
    /// Takes the next sample received; returns the sample just before it if that one was
    /// received too (none lost between).
    fn see(&mut self, e: &EstimateSample) -> Option<EstimateSample> {
        let before = self.previous.filter(|p| e.sequence == p.sequence + 1);
        match before {
            Some(p) if e.command_cycle != p.command_cycle && e.command_cycle != NO_CYCLE => {
                self.at = Some(e.cycle);
            }
            Some(_) => {}
            // A lost sample may have been where a fresh command arrived.
            None => self.at = None,
        }
        self.previous = Some(*e);
        before
    }
}

/// The next estimate, waiting at most `TIMEOUT`.
fn next(ports: &mut ClientPorts) -> EstimateSample {
    let start = Instant::now();
    loop {
        if let Some(e) = ports.receive_estimate().unwrap() {
            return e;
        }
        assert!(start.elapsed() < TIMEOUT, "no estimate within {TIMEOUT:?}");
        ports.wait_estimate_event(Duration::from_millis(100)).unwrap();
    }
}

#[test]
fn a_subscriber_receives_every_cycle_in_order() {
    let sandbox = Sandbox::new("order");
    let mut daemon = start(&sandbox);
    let mut ports = client(&sandbox, ClientRole { raw: true, controller: false });
    // Raw snapshots are lossless for a logger that keeps up (4096 buffered).
    let mut raws = Vec::new();
    let start = Instant::now();
    while raws.len() < 1000 {
        assert!(start.elapsed() < TIMEOUT, "only {} raw snapshots", raws.len());
        match ports.receive_raw().unwrap() {
            Some(r) => raws.push(r),
            None => std::thread::sleep(Duration::from_millis(2)),
        }
    }
    for w in raws.windows(2) {
        assert_eq!(w[1].sequence, w[0].sequence + 1, "gap in the raw stream");
        assert!(w[1].cycle > w[0].cycle);
    }
    // Estimates come in order (a gap would only mean this test fell 16 samples behind).
    let mut last = next(&mut ports);
    for _ in 0..200 {
        let e = next(&mut ports);
        assert!(e.sequence > last.sequence && e.cycle > last.cycle);
        last = e;
    }
    // Started with --no-rt: every sample says so.
    assert_ne!(last.flags & FLAG_RT_NOT_OBTAINED, 0);
    let stdout = daemon.stop_with_output();
    assert!(stdout.contains("DAC at 0.000 V"), "{stdout}");
    // The last sample announces the stop, with the DAC read back at 0 V.
    let mut final_sample = last;
    while let Some(e) = ports.receive_estimate().unwrap() {
        final_sample = e;
    }
    assert_ne!(final_sample.flags & FLAG_STOPPING, 0, "{final_sample:?}");
    assert_eq!(final_sample.command_volts, 0.0);
}

#[test]
fn a_killed_controller_gives_zero_volts_and_a_new_one_attaches() {
    let sandbox = Sandbox::new("kill9");
    let mut daemon = start(&sandbox);
    let mut ports = client(&sandbox, ClientRole::default());
    let mut first = controller(&sandbox);
    // Every sample goes through `fresh`, from the first on: the cycle that took the last
    // fresh command may come before the kill (a controller slowed by the load answers
    // seldom), and it is judged from the sample before it.
    let mut fresh = FreshCommand::default();
    // Wait until commands are applied.
    let start = Instant::now();
    loop {
        let e = next(&mut ports);
        fresh.see(&e);
        if e.command_cycle != NO_CYCLE && e.command_volts != 0.0 {
            break;
        }
        assert!(start.elapsed() < TIMEOUT, "the controller never attached");
    }
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    // The watchdog holds the last fresh command and trips in the first cycle run
    // `WATCHDOG_CYCLES` or more cycles after it (its timeout is a time on the cycle grid:
    // cycles skipped by an overrun count), with the DAC at 0 V.
    let start = Instant::now();
    let (tripped, before_trip) = loop {
        let e = next(&mut ports);
        let before = fresh.see(&e);
        if e.flags & FLAG_WATCHDOG_TRIPPED != 0 {
            assert_eq!(e.command_volts, 0.0);
            break (e, before);
        }
        assert!(start.elapsed() < TIMEOUT, "the watchdog never tripped");
    };
    let (Some(fresh_at), Some(before_trip)) = (fresh.at, before_trip) else {
        panic!("samples lost between the last command and the trip: this test fell behind")
    };
    // Not before the timeout, and in the first cycle run after it.
    let after = tripped.cycle - fresh_at;
    assert!(
        after >= WATCHDOG_CYCLES && before_trip.cycle - fresh_at < WATCHDOG_CYCLES,
        "tripped at cycle {}, {after} cycles after the last command (cycle {fresh_at}; the \
         cycle before the trip: {}; timeout {WATCHDOG_CYCLES} cycles)",
        tripped.cycle,
        before_trip.cycle
    );
    let tripped = tripped.cycle;
    // The daemon carries on, at 0 V, until a new controller attaches.
    let second = controller(&sandbox);
    let start = Instant::now();
    loop {
        let e = next(&mut ports);
        if e.flags & FLAG_WATCHDOG_TRIPPED == 0 && e.command_cycle != NO_CYCLE {
            assert!(e.cycle > tripped);
            break;
        }
        assert_eq!(e.command_volts, 0.0, "no command may apply between the two controllers");
        assert!(start.elapsed() < TIMEOUT, "the second controller never attached");
    }
    let stdout = daemon.stop_with_output();
    assert!(stdout.contains("DAC at 0.000 V"), "{stdout}");
    drop(second);
}
