//! iceoryx2's own publish → receive latency on this machine, measured the way stampd uses
//! it, to put beside `stampctl latency` (README, "Latency and the control path"): plain
//! iceoryx2 (default service settings, none of stampd's code), one publisher thread and one
//! subscriber thread on two CPUs, a 176-byte payload (an `EstimateSample`) that carries the
//! publisher's `CLOCK_MONOTONIC` time taken right before `send`.
//!
//! - `--period-us P` (default 1000): the publisher sleeps to each period's deadline, as the
//!   daemon does; `0` sends as soon as the subscriber has the previous sample (back to back,
//!   every cache line hot, as iceoryx2's ping-pong benchmark runs).
//! - `--event`: the subscriber blocks on an event the publisher signals after each send (the
//!   event path of `stampctl latency`); without it, it busy-polls `receive()` (the spinning
//!   path).
//! - `--stampd-qos`: the estimate service with the daemon's settings (a 4096-sample
//!   subscriber buffer, history 1, safe overflow, up to 16 subscribers, one loaned sample,
//!   `DiscardData`) instead of iceoryx2's defaults.
//! - `--subscriber-buffer N` (with `--stampd-qos`): the subscriber asks for a buffer of N
//!   samples (iceoryx2's `buffer_size`, at most the service's 4096) instead of the service's
//!   maximum.
//! - `--client-loop`: the subscriber polls as `stampd_client`'s `Client::wait` does in spin
//!   mode (drain every pending sample, then a clock read for the timeout, then stamp the
//!   time once the newest is in hand), instead of stamping right after `receive()` returns
//!   a sample.
//!
//! ```text
//! cargo build --release -p ipc --example iceoryx2_floor
//! chrt -f 80 target/release/examples/iceoryx2_floor --period-us 1000 --samples 10000
//! ```

use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Duration;

mod common;

use common::{now_ns, pin, OneWay, Pace};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory;
use shm_schema::EstimateSample;

struct Args {
    period_us: u64,
    samples: usize,
    event: bool,
    publisher_cpu: usize,
    subscriber_cpu: usize,
    stampd_qos: bool,
    client_loop: bool,
    subscriber_buffer: usize,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        period_us: 1000,
        samples: 10_000,
        event: false,
        publisher_cpu: 1,
        subscriber_cpu: 0,
        stampd_qos: false,
        client_loop: false,
        subscriber_buffer: 0,
    };
    common::parse_flags(|flag, value| {
        match flag {
            "--period-us" => a.period_us = value()?,
            "--samples" => a.samples = value()? as usize,
            "--publisher-cpu" => a.publisher_cpu = value()? as usize,
            "--subscriber-cpu" => a.subscriber_cpu = value()? as usize,
            "--event" => a.event = true,
            "--stampd-qos" => a.stampd_qos = true,
            "--client-loop" => a.client_loop = true,
            "--subscriber-buffer" => a.subscriber_buffer = value()? as usize,
            other => return Err(format!("unknown option {other}")),
        }
        Ok(())
    })?;
    Ok(a)
}

/// The publisher created the services.
const CREATED: u8 = 1;
/// The subscriber and listener exist.
const SUBSCRIBED: u8 = 2;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn node(root: &std::path::Path) -> Res<Node<ipc::Service>> {
    let mut config = iceoryx2::config::Config::default();
    let root = format!("{}/", root.to_str().ok_or("the root is not UTF-8")?);
    config.global.set_root_path(&iceoryx2::prelude::Path::new(root.as_bytes())?);
    Ok(NodeBuilder::new()
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()?)
}

/// The node under `root` and the two services both sides open (or create, whichever comes
/// first): the estimates and their event.
struct Services {
    estimates: port_factory::publish_subscribe::PortFactory<ipc::Service, EstimateSample, ()>,
    events: port_factory::event::PortFactory<ipc::Service>,
    // Dropped last, after the services.
    _node: Node<ipc::Service>,
}

fn services(root: &std::path::Path, stampd_qos: bool) -> Res<Services> {
    let node = node(root)?;
    let builder =
        node.service_builder(&"floor/estimate".try_into()?).publish_subscribe::<EstimateSample>();
    // The daemon's estimate service (ipc's `Qos::of(Service::Estimate)`).
    let builder = if stampd_qos {
        builder
            .max_publishers(1)
            .max_subscribers(16)
            .subscriber_max_buffer_size(4096)
            .history_size(1)
            .enable_safe_overflow(true)
            .subscriber_max_borrowed_samples(2)
    } else {
        builder
    };
    let estimates = builder.open_or_create()?;
    let events = node.service_builder(&"floor/event".try_into()?).event().open_or_create()?;
    Ok(Services { estimates, events, _node: node })
}

fn publisher(a: &Args, root: &std::path::Path, received: &AtomicU64, ready: &AtomicU8) -> Res<()> {
    pin(a.publisher_cpu);
    let services = services(root, a.stampd_qos)?;
    let publisher = if a.stampd_qos {
        services
            .estimates
            .publisher_builder()
            .max_loaned_samples(1)
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()?
    } else {
        services.estimates.publisher_builder().create()?
    };
    let notifier = services.events.notifier_builder().create()?;
    ready.store(CREATED, Ordering::Release);
    for _ in 0..10_000 {
        if ready.load(Ordering::Acquire) == SUBSCRIBED {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    if ready.load(Ordering::Acquire) != SUBSCRIBED {
        return Err("the subscriber did not come within 10 s".into());
    }
    // Connect to the subscriber now, not at the first send.
    publisher.update_connections()?;
    let mut pace = Pace::new(a.period_us * 1000);
    for k in 0..a.samples as u64 {
        pace.wait(k, received);
        let sample = publisher.loan_uninit()?;
        let mut sample =
            sample.write_payload(EstimateSample { sequence: k, ..EstimateSample::default() });
        sample.payload_mut().publish_ns = now_ns();
        sample.send()?;
        if a.event {
            notifier.notify()?;
        }
    }
    Ok(())
}

fn subscriber(
    a: &Args,
    root: &std::path::Path,
    received: &AtomicU64,
    ready: &AtomicU8,
) -> Res<Vec<u64>> {
    pin(a.subscriber_cpu);
    while ready.load(Ordering::Acquire) != CREATED {
        std::thread::sleep(Duration::from_millis(1));
    }
    let services = services(root, a.stampd_qos)?;
    let subscriber = if a.stampd_qos {
        let builder = services.estimates.subscriber_builder().history_request(1);
        match a.subscriber_buffer {
            0 => builder.create()?,
            n => builder.buffer_size(n).create()?,
        }
    } else {
        services.estimates.subscriber_builder().create()?
    };
    let listener = services.events.listener_builder().create()?;
    ready.store(SUBSCRIBED, Ordering::Release);
    let mut one_way = OneWay::new(a.samples);
    while !one_way.done() {
        if a.event {
            listener.blocking_wait(|_| {})?;
        }
        if a.client_loop {
            // Client::wait in spin mode: drain, then (nothing yet) a clock read for the
            // timeout and a spin hint; stamp once the newest sample is in hand.
            let mut got = None;
            while let Some(s) = subscriber.receive()? {
                got = Some(*s.payload());
            }
            match got {
                Some(s) => one_way.note(now_ns(), s.publish_ns, s.sequence, received),
                None => {
                    std::hint::black_box(std::time::Instant::now());
                    std::hint::spin_loop();
                }
            }
            continue;
        }
        while let Some(s) = subscriber.receive()? {
            let t = now_ns();
            one_way.note(t, s.payload().publish_ns, s.payload().sequence, received);
        }
    }
    Ok(one_way.times)
}

fn main() -> Res<()> {
    let a = Arc::new(parse()?);
    common::at_least_one(a.samples)?;
    let root = tempfile::Builder::new().prefix("iox-floor").tempdir_in("/tmp")?;
    let (a2, r2) = (a.clone(), root.path().to_path_buf());
    let one_way = common::run_pair(
        |(received, ready)| publisher(&a, root.path(), received, ready),
        move |(received, ready)| subscriber(&a2, &r2, received, ready).map_err(|e| e.to_string()),
    )?;
    println!(
        "iceoryx2 publish -> receive, 176 B, {}{}{}{}, period {} us, CPUs {} -> {}, {} of {} samples: {}",
        if a.event { "event wake-up" } else { "busy poll" },
        if a.stampd_qos { ", stampd's QoS" } else { "" },
        match a.subscriber_buffer {
            0 => String::new(),
            n => format!(", subscriber buffer {n}"),
        },
        if a.client_loop { ", client's loop" } else { "" },
        a.period_us,
        a.publisher_cpu,
        a.subscriber_cpu,
        one_way.len(),
        a.samples,
        common::percentiles(&one_way)
    );
    Ok(())
}
