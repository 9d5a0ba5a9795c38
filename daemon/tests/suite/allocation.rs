//! The servo loop's own code allocates nothing per cycle: a counting global allocator,
//! armed on the loop's thread only, over 20 000 cycles on the virtual backend with the
//! in-memory publisher, a controller, the event queue and statistics; and again with a
//! stamp-lab model applied live.

use crate::common;

use daemon::MemoryPublisher;
use hw_sim::FaultSchedule;

// Counts per thread, so tests running in parallel do not see each other's allocations.
#[test]
fn the_loop_allocates_nothing_per_cycle() {
    let s = common::settings("[loop]\nstats_every = 100\n[record]\ndir = \"/nonexistent\"\n");
    assert!(s.record_cycles, "cycle records exercise the event path too");
    let publisher = MemoryPublisher::new(256)
        .with_responder(common::responder(|e| Some(0.001 * (e.cycle % 7) as f64)));
    let dev = common::device(common::constant(3000.0), FaultSchedule::none());
    let (tx, rx) = crossbeam_channel::bounded(1024);
    let mut servo = common::virtual_loop(s, dev, publisher).with_events(tx);
    // Warm up: rings fill, decoders prime.
    for _ in 0..1000 {
        servo.run_cycle();
    }
    let mut n = 0;
    for k in 0..20_000 {
        n += testkit::measure(|| servo.run_cycle()).1.allocs;
        // Drain part of the time (not counted), so both a full and a draining queue are
        // exercised.
        if k % 3000 == 0 {
            while rx.try_recv().is_ok() {}
        }
    }
    assert_eq!(n, 0, "{n} allocations in 20 000 cycles");
    let last = servo.publisher().estimates().last().copied().unwrap();
    assert_eq!(last.cycle, 20_999);
    assert!(servo.counters().events_dropped > 0, "the queue filled up");
    // And the loop really did its work: 3000 counts/s.
    assert!((last.velocity - 3000.0).abs() < 1.0, "{}", last.velocity);
}

#[test]
fn the_same_cycle_loop_allocates_nothing_per_cycle() {
    let s = common::settings("[loop]\nstats_every = 100\nsame_cycle = true\n");
    assert!(s.same_cycle);
    // Answers two cycles in three: the wait runs to the command deadline on the third.
    let publisher = MemoryPublisher::new(256).with_responder(common::responder(|e| {
        (e.cycle % 3 != 0).then_some(0.001 * (e.cycle % 7) as f64)
    }));
    let dev = common::device(common::constant(3000.0), FaultSchedule::none());
    let mut servo = common::virtual_loop(s, dev, publisher);
    for _ in 0..1000 {
        servo.run_cycle();
    }
    let mut n = 0;
    for _ in 0..20_000 {
        n += testkit::measure(|| servo.run_cycle()).1.allocs;
    }
    assert_eq!(n, 0, "{n} allocations in 20 000 cycles");
    let c = servo.counters();
    assert!(c.commands_same_cycle > 10_000, "{c:?}");
    assert!(c.commands_late > 5_000, "{c:?}");
    assert_eq!(c.overruns, 0);
}

/// Every effect stamp-lab fits: a per-transition table, delay, torsion, play with a lag,
/// clock drift.
const MODEL: &str = r#"
format = "stamp-lab-model/1"
counts_per_rev = 400
[eccentricity]
amplitude = 0.1
phase = 0.7
[quadrature_phase]
offsets = [0.004, -0.002, 0.002, -0.004]
[delay]
seconds = 2e-6
[torsion]
counts_per_volt = 0.5
counts_per_acceleration = 1e-5
[backlash]
gap = -0.3
lag_s = 0.005
[clock_drift]
ppm = 50.0
"#;

#[test]
fn the_loop_with_a_model_allocates_nothing_per_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.toml");
    std::fs::write(&path, MODEL).unwrap();
    let mut config = daemon::Config::default();
    config.model.path = Some(path);
    let model = daemon::load_model(&config).unwrap().unwrap();
    assert_eq!(model.effects().len(), 6);
    // A command that changes sign every 50 cycles: the side of the play flips, torsion and
    // acceleration terms move.
    let make = || {
        let publisher = MemoryPublisher::new(256).with_responder(common::responder(|e| {
            Some(if (e.cycle / 50) % 2 == 0 { 0.4 } else { -0.4 })
        }));
        let dev = common::device(common::constant(3000.0), FaultSchedule::none());
        common::virtual_loop(common::settings(""), dev, publisher)
    };
    let mut servo = make().with_model(model).unwrap();
    for _ in 0..1000 {
        servo.run_cycle();
    }
    let ((), tally) = testkit::measure(|| {
        for _ in 0..20_000 {
            servo.run_cycle();
        }
    });
    let n = tally.allocs;
    assert_eq!(n, 0, "{n} allocations in 20 000 cycles with a model");
    // The loop did its work: 3000 counts/s (the model's per-transition table is not this
    // ideal encoder's, so the velocity is off by a little).
    let last = servo.publisher().estimates().last().copied().unwrap();
    assert!((last.velocity - 3000.0).abs() < 100.0, "{}", last.velocity);
    // The corrections were applied: the same run without the model estimates otherwise.
    let mut plain = make();
    for _ in 0..21_000 {
        plain.run_cycle();
    }
    let moved = servo
        .publisher()
        .estimates()
        .zip(plain.publisher().estimates())
        .map(|(a, b)| (a.position - b.position).abs())
        .fold(0.0f64, f64::max);
    assert!(moved > 0.1, "the model moved the estimates by {moved} at most");
}

#[test]
fn the_counter_sees_an_allocation() {
    let (v, tally) = testkit::measure(|| std::hint::black_box(vec![1u8; 10]));
    drop(v);
    assert!(tally.allocs >= 1);
}
