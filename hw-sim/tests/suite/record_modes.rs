//! Device settings from the scenario reach the recording: skip and delay storage modes,
//! clock drift and the 50-bit wrap of the stamp clock.

use crate::record_support;

use record_support::record;

#[test]
fn skip_mode_stores_every_fourth_transition() {
    let r = record("slow-1000-counts-s", &["device.ch1.mode=skip", "device.ch1.skip_delay=3"]);
    assert_eq!(r.rec.meta.ch1.skip, 3);
    let counts: Vec<i64> = r.rec.edges_of(1).map(|e| e.count).collect();
    assert!(counts.len() > 40);
    assert!(counts.windows(2).all(|w| w[1] - w[0] == 4), "{counts:?}");
    // Channel 2 keeps every transition.
    assert!(r.rec.meta.ch2.unwrap().all_edges);
    assert!(r.rec.edges_of(2).collect::<Vec<_>>().windows(2).all(|w| w[1].count - w[0].count == 1));
}

#[test]
fn delay_mode_stores_after_the_delay_and_the_recording_reads_back() {
    // 60 × 25 µs = 1.5 ms of delay at one transition per ms: every second one is stored.
    let r = record("slow-1000-counts-s", &["device.ch1.mode=delay", "device.ch1.skip_delay=60"]);
    let edges: Vec<_> = r.rec.edges_of(1).collect();
    assert!(edges.windows(2).all(|w| w[1].count - w[0].count == 2));
    assert!(edges.windows(2).all(|w| w[1].t - w[0].t >= 30_000));
    assert_eq!(r.rec.meta.ch1.skip, 1, "largest gap found by the first pass");
}

#[test]
fn drift_and_wrap_show_in_the_freeze_times() {
    let start = (1_u64 << 50) - 1_000_000;
    let r = record(
        "slow-1000-counts-s",
        &["device.drift_ppm=100.0", &format!("device.start_tick={start}")],
    );
    for c in &r.rec.cycles {
        let ideal = c.cycle as f64 * 20_000.0 * (1.0 + 100e-6);
        assert!((c.t as f64 - start as f64 - ideal).abs() <= 1.0, "cycle {}", c.cycle);
    }
    // Unwrapped past 2^50 (at 50 ms) and still increasing.
    assert!(r.rec.cycles.last().unwrap().t > 1 << 50);
    assert!(r.rec.edges.iter().any(|e| e.t > 1 << 50));
    // Stamps drift with the clock: transition c of channel 1 at (c - 0.5) ms of true time.
    for e in r.rec.edges_of(1) {
        let t = (e.count as f64 - 0.5) * 1e-3;
        let tick = start as f64 + t * 20e6 * (1.0 + 100e-6);
        assert!((e.t as f64 - tick).abs() <= 1.0, "count {}", e.count);
    }
}
