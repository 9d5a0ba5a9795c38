//! The servo loop's own IPC cost per cycle against the number of estimate subscribers
//! (issue 13.4), at a real period: [`DaemonPorts`] on CPU 1 publishing one estimate per
//! period after an absolute sleep, as the daemon's loop does, with its relay thread where
//! the daemon puts it (the loop's CPU, one SCHED_FIFO priority below the loop), and
//! `--subscribers` clients on CPU 0 (the first the controller, the others served by the
//! relay), spinning on their samples or blocked on their events. Only the loop's part of
//! each cycle is timed: `publish_estimate_finished`, i.e. the loan, the copy, the send to
//! the loop's queues and the wake of the relay. The relay's pass and the clients' receives
//! run in the loop's idle time, as in production, and are not in the figure (unlike
//! `benches/publish.rs`, which runs back to back on one CPU).
//!
//! - `--period-us P` (default 1000), `--cycles N` (default 10 000; 200 more first, untimed).
//! - `--subscribers S` (default 1, at most 16).
//! - `--wait`: the clients block on their events (each signalled every cycle: the
//!   controller by the loop, the others by the relay); without it they busy-poll and never
//!   listen.
//! - `--relay-cpu C` (default 1, the loop's): where the relay thread runs.
//!
//! Run it at real-time priority (the loop keeps the process's; the relay gets one below it,
//! the clients ten below): `chrt -f 80 target/release/examples/cycle_cost --subscribers 16`.
//! Prints the loop's time per cycle (p50, p99, p99.9, max) and its two parts, what the
//! clients received, how late the loop woke (a run with over 5 % of its cycles a period
//! late, held by other real-time work on its CPU, is flagged: no run at the period), then
//! the relay's wake alone (the atomic add and `Thread::unpark` of a
//! parked thread set up as the relay is) at the same period.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

// Not every helper of the examples is used here.
#[allow(dead_code)]
mod common;

use common::{now_ns, pin, sleep_until};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig};
use shm_schema::EstimateSample;

const LOOP_CPU: usize = 1;
const CLIENT_CPU: usize = 0;
/// Cycles published before the timed ones (connections made, caches and pages warm).
const WARM_UP: u64 = 200;

struct Args {
    period_us: u64,
    cycles: usize,
    subscribers: usize,
    wait: bool,
    relay_cpu: usize,
}

fn parse() -> Result<Args, String> {
    let mut a =
        Args { period_us: 1000, cycles: 10_000, subscribers: 1, wait: false, relay_cpu: LOOP_CPU };
    common::parse_flags(|flag, value| {
        match flag {
            "--period-us" => a.period_us = value()?,
            "--cycles" => a.cycles = value()? as usize,
            "--subscribers" => a.subscribers = value()? as usize,
            "--wait" => a.wait = true,
            "--relay-cpu" => a.relay_cpu = value()? as usize,
            other => return Err(format!("unknown option {other}")),
        }
        Ok(())
    })?;
    if !(1..=16).contains(&a.subscribers) {
        return Err(format!("--subscribers {} is outside 1..=16", a.subscribers));
    }
    if a.period_us == 0 {
        return Err("--period-us must be at least 1".into());
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if a.relay_cpu >= cpus {
        return Err(format!(
            "--relay-cpu {} is not a CPU of this machine (0 to {})",
            a.relay_cpu,
            cpus - 1
        ));
    }
    Ok(a)
}

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The calling thread's SCHED_FIFO priority, `None` when it is not a FIFO thread.
fn fifo_priority() -> Option<i32> {
    // SAFETY: pid 0 is the calling thread; `param` is a valid, writable sched_param.
    unsafe {
        let mut param: libc::sched_param = std::mem::zeroed();
        (libc::sched_getscheduler(0) == libc::SCHED_FIFO
            && libc::sched_getparam(0, &mut param) == 0)
            .then_some(param.sched_priority)
    }
}

/// Sets the calling thread to SCHED_FIFO `priority` (best effort: without the rights it
/// keeps what it has).
fn set_fifo(priority: i32) {
    let param = libc::sched_param { sched_priority: priority.max(1) };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param for SCHED_FIFO.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
}

/// What the loop and the clients share.
#[derive(Default)]
struct Shared {
    /// Clients with their ports open (and, with `--wait`, their listeners connected).
    ready: AtomicUsize,
    stop: AtomicBool,
    /// Estimates received, summed over the clients.
    received: AtomicU64,
}

/// One client's pass over what is pending: the number of estimates it took.
fn take_all(client: &mut ClientPorts) -> Res<u64> {
    let mut n = 0;
    while client.receive_estimate()?.is_some() {
        n += 1;
    }
    Ok(n)
}

fn open_client(config: &IpcConfig, controller: bool, wait: bool) -> Res<ClientPorts> {
    let mut client = ClientPorts::open(config, ClientRole { raw: false, controller })?;
    if wait {
        // Connect the listener now: from here on the client is signalled every cycle.
        client.try_estimate_event()?;
    }
    Ok(client)
}

/// The spinning clients: one thread polls them all in turn (they never listen).
fn spinning_clients(config: &IpcConfig, n: usize, shared: &Shared) -> Res<()> {
    let mut clients =
        (0..n).map(|i| open_client(config, i == 0, false)).collect::<Res<Vec<_>>>()?;
    shared.ready.fetch_add(n, Ordering::Release);
    while !shared.stop.load(Ordering::Acquire) {
        for client in &mut clients {
            shared.received.fetch_add(take_all(client)?, Ordering::Relaxed);
        }
        std::hint::spin_loop();
    }
    Ok(())
}

/// One waiting client on a thread of its own: blocks on its event, then takes what came.
fn waiting_client(config: &IpcConfig, controller: bool, shared: &Shared) -> Res<()> {
    let mut client = open_client(config, controller, true)?;
    shared.ready.fetch_add(1, Ordering::Release);
    while !shared.stop.load(Ordering::Acquire) {
        client.wait_estimate_event(Duration::from_millis(100))?;
        shared.received.fetch_add(take_all(&mut client)?, Ordering::Relaxed);
    }
    Ok(())
}

/// Starts the clients on CPU 0, ten priorities below the loop when it is a FIFO thread.
fn start_clients(
    a: &Args,
    config: &IpcConfig,
    shared: &Arc<Shared>,
) -> Vec<std::thread::JoinHandle<Result<(), String>>> {
    let priority = fifo_priority().map(|p| p - 10);
    let spawn = |body: Box<dyn FnOnce() -> Res<()> + Send>| {
        std::thread::spawn(move || {
            pin(CLIENT_CPU);
            if let Some(p) = priority {
                set_fifo(p);
            }
            body().map_err(|e| e.to_string())
        })
    };
    if !a.wait {
        let (config, shared, n) = (config.clone(), Arc::clone(shared), a.subscribers);
        return vec![spawn(Box::new(move || spinning_clients(&config, n, &shared)))];
    }
    (0..a.subscribers)
        .map(|i| {
            let (config, shared) = (config.clone(), Arc::clone(shared));
            spawn(Box::new(move || waiting_client(&config, i == 0, &shared)))
        })
        .collect()
}

/// The relay thread's set-up, as the daemon's: one FIFO priority below the loop, on
/// `cpu`.
fn relay_setup(cpu: usize) -> ipc::WakerSetup {
    let priority = fifo_priority();
    Box::new(move || {
        pin(cpu);
        if let Some(p) = priority {
            set_fifo(p - 1);
        }
    })
}

/// What the loop measured, ns per cycle: the whole publish, and its two parts on either
/// side of the stamp taken right before the send (`publish_ns`, as the daemon stamps it).
struct Times {
    whole: Vec<u64>,
    /// The loan and the copy into shared memory.
    loan: Vec<u64>,
    /// The send to the loop's queues, the units' connections, the controller's signal and
    /// the relay's wake.
    send: Vec<u64>,
    /// How late the loop woke after each deadline: a run where other real-time work holds
    /// the loop's CPU publishes late, back to back, and is no run at the period.
    late: Vec<u64>,
}

/// The loop: one publish per period, the publish alone timed.
fn run_loop(a: &Args, daemon: &mut DaemonPorts) -> Res<Times> {
    let period_ns = a.period_us * 1000;
    let with = || Vec::with_capacity(a.cycles);
    let mut times = Times { whole: with(), loan: with(), send: with(), late: with() };
    let mut deadline = now_ns() + 10_000_000;
    for k in 0..WARM_UP + a.cycles as u64 {
        sleep_until(deadline);
        let start = now_ns();
        let late = start.saturating_sub(deadline);
        deadline += period_ns;
        let sample = EstimateSample { sequence: k, ..EstimateSample::default() };
        let sent = daemon.publish_estimate_finished(&sample, |s| s.publish_ns = now_ns())?;
        let end = now_ns();
        if k >= WARM_UP {
            times.whole.push(end - start);
            times.loan.push(sent.publish_ns - start);
            times.send.push(end - sent.publish_ns);
            times.late.push(late);
        }
    }
    for v in [&mut times.whole, &mut times.loan, &mut times.send, &mut times.late] {
        v.sort_unstable();
    }
    Ok(times)
}

/// Cycles of the bare wake's measurement.
const WAKE_CYCLES: u64 = 2000;

/// The relay's wake alone, as the loop makes it (an atomic add and `Thread::unpark`), at the
/// same period, of a parked thread set up as the relay is: what of the loop's cost the
/// wake is.
fn bare_wake(a: &Args) -> Res<(Vec<u64>, usize)> {
    let requested = Arc::new(AtomicU64::new(0));
    let theirs = Arc::clone(&requested);
    let setup = relay_setup(a.relay_cpu);
    let parked = std::thread::spawn(move || {
        setup();
        let mut done = 0;
        loop {
            match theirs.load(Ordering::Acquire) {
                u64::MAX => return,
                r if r == done => std::thread::park(),
                r => done = r,
            }
        }
    });
    let mut times = Vec::with_capacity(WAKE_CYCLES as usize);
    let mut behind = 0;
    let mut deadline = now_ns() + 10_000_000;
    for _ in 0..WARM_UP + WAKE_CYCLES {
        sleep_until(deadline);
        let start = now_ns();
        behind += usize::from(start >= deadline + a.period_us * 1000);
        deadline += a.period_us * 1000;
        requested.fetch_add(1, Ordering::Release);
        parked.thread().unpark();
        times.push(now_ns() - start);
    }
    requested.store(u64::MAX, Ordering::Release);
    parked.thread().unpark();
    parked.join().map_err(|_| "the parked thread panicked")?;
    let mut times = times.split_off(WARM_UP as usize);
    times.sort_unstable();
    Ok((times, behind))
}

/// How many of `cycles` woke a period or more late, flagged when over 5 %: held by other
/// real-time work on its CPU, the loop runs back to back (the relay never parked), which
/// is no run at the period.
fn behind_note(behind: usize, cycles: usize) -> String {
    let flag = if behind * 20 > cycles { " (over 5 %: NOT A RUN AT THE PERIOD)" } else { "" };
    format!("{behind} of {cycles} cycles woke a period or more late{flag}")
}

fn main() -> Res<()> {
    let a = parse()?;
    common::at_least_one(a.cycles)?;
    pin(LOOP_CPU);
    let root = tempfile::Builder::new().prefix("iox-cost").tempdir_in("/tmp")?;
    let mut config = IpcConfig::with_prefix(&format!("cycle-cost/{}", std::process::id()));
    config.root = Some(root.path().to_path_buf());
    let mut daemon = DaemonPorts::with_waker_setup(&config, relay_setup(a.relay_cpu))?;
    let shared = Arc::new(Shared::default());
    let mut clients = start_clients(&a, &config, &shared);
    let started = Instant::now();
    while shared.ready.load(Ordering::Acquire) < a.subscribers {
        if let Some(i) = clients.iter().position(|c| c.is_finished()) {
            let why = clients.swap_remove(i).join().map_err(|_| "a client panicked")?.err();
            return Err(
                format!("a client ended before the run: {}", why.unwrap_or_default()).into()
            );
        }
        if started.elapsed() > Duration::from_secs(10) {
            return Err("the clients did not open their ports within 10 s".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    daemon.update_connections()?;
    let queues = daemon.loop_estimate_queues();
    let times = run_loop(&a, &mut daemon)?;
    // Let the relay and the clients take the last estimates (at most 1 s).
    let published = WARM_UP + a.cycles as u64;
    let wanted = published * a.subscribers as u64;
    let settle = Instant::now();
    while shared.received.load(Ordering::Acquire) < wanted && settle.elapsed().as_secs() < 1 {
        std::thread::sleep(Duration::from_millis(1));
    }
    shared.stop.store(true, Ordering::Release);
    for client in clients {
        client.join().map_err(|_| "a client panicked")??;
    }
    println!(
        "loop's publish per cycle, {} subscribers ({}), period {} us, loop CPU {LOOP_CPU}, relay CPU {}, {} cycles: {}; loan and copy {}; send, signal and wake {}; the loop's queues {queues}, relayed {}, relay lost {}, received {} of {wanted}",
        a.subscribers,
        if a.wait { "waiting" } else { "spinning" },
        a.period_us,
        a.relay_cpu,
        a.cycles,
        common::percentiles(&times.whole),
        common::percentiles(&times.loan),
        common::percentiles(&times.send),
        daemon.relayed_estimates(),
        daemon.relay_lost(),
        shared.received.load(Ordering::Acquire),
    );
    let period_ns = a.period_us * 1000;
    let behind = times.late.iter().filter(|&&l| l >= period_ns).count();
    println!(
        "  the loop's wake-up after its deadline: {}; {}",
        common::percentiles(&times.late),
        behind_note(behind, a.cycles)
    );
    let (wake, wake_behind) = bare_wake(&a)?;
    println!(
        "  the relay's wake alone (atomic add and unpark of a parked thread on CPU {}), {WAKE_CYCLES} cycles: {}; {}",
        a.relay_cpu,
        common::percentiles(&wake),
        behind_note(wake_behind, WAKE_CYCLES as usize)
    );
    Ok(())
}
