//! stampd's IPC layer alone, publish → receive: [`DaemonPorts`] on one thread (stamping
//! `publish_ns` right before the send, as the daemon does), one [`ClientPorts`] on another
//! CPU, no servo loop. Puts the controller's and the other clients' event paths side by
//! side (the loop signals the controller itself; the others are signalled by the daemon's
//! waker thread, one thread hop later), and the layer's spinning path beside
//! `iceoryx2_floor` (same payload, same CPUs, same periods).
//!
//! - `--period-us P` (default 1000): the publisher sleeps to each period's deadline; `0`
//!   publishes as soon as the client has the previous sample (back to back).
//! - `--observer`: the client is not the controller (it waits on the estimate event);
//!   without it, it is the controller (its own event).
//! - `--spin`: the client busy-polls instead of blocking on the event.
//! - `--touch-kib N` (default 0): before each publish the publisher writes N KiB of a
//!   buffer of its own, as the servo loop's cycle (device, estimator, raw snapshot) runs
//!   between its wake-up and the publish: iceoryx2's lines leave the publisher's L1/L2.
//!
//! ```text
//! cargo build --release -p ipc --example wake_path
//! chrt -f 80 target/release/examples/wake_path --period-us 1000 --samples 10000 --observer
//! ```

use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Duration;

mod common;

use common::{now_ns, pin, OneWay, Pace};
use ipc::{ClientPorts, ClientRole, DaemonPorts, IpcConfig};
use shm_schema::EstimateSample;

struct Args {
    period_us: u64,
    samples: usize,
    observer: bool,
    spin: bool,
    touch_kib: usize,
}

fn parse() -> Result<Args, String> {
    let mut a =
        Args { period_us: 1000, samples: 10_000, observer: false, spin: false, touch_kib: 0 };
    common::parse_flags(|flag, value| {
        match flag {
            "--period-us" => a.period_us = value()?,
            "--samples" => a.samples = value()? as usize,
            "--observer" => a.observer = true,
            "--spin" => a.spin = true,
            "--touch-kib" => a.touch_kib = value()? as usize,
            other => return Err(format!("unknown option {other}")),
        }
        Ok(())
    })?;
    Ok(a)
}

type Res<T> = Result<T, Box<dyn std::error::Error>>;

const CREATED: u8 = 1;
const SUBSCRIBED: u8 = 2;

fn publisher(a: &Args, config: &IpcConfig, received: &AtomicU64, ready: &AtomicU8) -> Res<()> {
    pin(1);
    let mut daemon = DaemonPorts::new(config)?;
    ready.store(CREATED, Ordering::Release);
    while ready.load(Ordering::Acquire) != SUBSCRIBED {
        std::thread::sleep(Duration::from_millis(1));
    }
    daemon.update_connections()?;
    let mut pace = Pace::new(a.period_us * 1000);
    let mut work = vec![0u8; a.touch_kib * 1024];
    for k in 0..a.samples as u64 {
        pace.wait(k, received);
        // One write per cache line, as a cycle's work touches its data.
        for line in work.chunks_mut(64) {
            line[0] = line[0].wrapping_add(1);
        }
        std::hint::black_box(&mut work);
        let sample = EstimateSample { sequence: k, ..EstimateSample::default() };
        daemon.publish_estimate_finished(&sample, |s| s.publish_ns = now_ns())?;
    }
    // Let the client take the last one before the ports go (at most 10 s).
    for _ in 0..10_000 {
        if received.load(Ordering::Acquire) >= a.samples as u64 {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}

fn client(a: &Args, config: &IpcConfig, received: &AtomicU64, ready: &AtomicU8) -> Res<Vec<u64>> {
    pin(0);
    while ready.load(Ordering::Acquire) != CREATED {
        std::thread::sleep(Duration::from_millis(1));
    }
    let role = ClientRole { raw: false, controller: !a.observer };
    let mut client = ClientPorts::open(config, role)?;
    if !a.spin {
        // Connect the listener before the first estimate.
        client.try_estimate_event()?;
    }
    ready.store(SUBSCRIBED, Ordering::Release);
    let mut one_way = OneWay::new(a.samples);
    let mut started = std::time::Instant::now();
    while !one_way.done() {
        // A wait may return early without a signal (as `Client::wait` knows): wait again
        // until a sample is there or 5 s passed.
        if !a.spin && !client.wait_estimate_event(Duration::from_secs(5))? {
            if started.elapsed() > Duration::from_secs(5) {
                let newest = one_way.newest;
                return Err(format!("nothing after sample {newest:?} within 5 s").into());
            }
        } else {
            started = std::time::Instant::now();
        }
        while let Some(s) = client.receive_estimate()? {
            one_way.note(now_ns(), s.publish_ns, s.sequence, received);
        }
    }
    Ok(one_way.times)
}

fn main() -> Res<()> {
    let a = Arc::new(parse()?);
    common::at_least_one(a.samples)?;
    let root = tempfile::Builder::new().prefix("iox-wake").tempdir_in("/tmp")?;
    let mut config = IpcConfig::with_prefix(&format!("wake-path/{}", std::process::id()));
    config.root = Some(root.path().to_path_buf());
    let (a2, c2) = (a.clone(), config.clone());
    let one_way = common::run_pair(
        |(received, ready)| publisher(&a, &config, received, ready),
        move |(received, ready)| client(&a2, &c2, received, ready).map_err(|e| e.to_string()),
    )?;
    println!(
        "stampd ipc publish -> receive, {} {}, period {} us, {} KiB touched, CPUs 1 -> 0, {} of {} samples: {}",
        if a.observer { "observer" } else { "controller" },
        if a.spin { "busy poll" } else { "event wake-up" },
        a.period_us,
        a.touch_kib,
        one_way.len(),
        a.samples,
        common::percentiles(&one_way)
    );
    Ok(())
}
