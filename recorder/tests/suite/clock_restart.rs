//! A device that reconnects with a restarted clock and counter (the vendor backend's
//! behaviour): the recording keeps every row, `t` stays monotonic, and the first edge of each
//! channel after it is marked as after a gap. Also: a recorder flushes on its interval, so a
//! killed writer's rows are on disk.

use recorder::{RecorderOptions, SnapshotRecorder};
use recording::{Channel1Meta, Channel2Meta, Meta, Recording, SourceKind};
use shm_schema::{RawChannel, RawSnapshot, RawStampPair, FLAG_DEVICE_RECONNECTED};

/// Ticks per cycle: 1 kHz at 20 MHz.
const PERIOD: u64 = 20_000;

fn meta() -> Meta {
    let ch1 = Channel1Meta { counts_per_rev: 400, skip: 0 };
    let mut m = Meta::new(20e6, 1000.0, ch1, SourceKind::Stampd);
    m.ch2 = Some(Channel2Meta { counts_per_rev: 20_000, all_edges: false });
    m
}

/// A channel moving up one count per `every` ticks since `origin` (device time `now`):
/// the five newest transitions in its registers.
fn channel(now: u64, every: u64) -> RawChannel {
    let n = now / every;
    let mut ch = RawChannel { enabled: 1, count: n as i64, ..RawChannel::default() };
    for k in 0..5u64 {
        let c = n.saturating_sub(k);
        ch.pairs[k as usize] = RawStampPair { count: c as u32, _reserved: 0, stamp: c * every };
    }
    ch
}

/// Cycle `cycle` at device time `now`, host time `host_ns`.
fn snapshot(cycle: u64, now: u64, host_ns: u64, flags: u32) -> RawSnapshot {
    RawSnapshot {
        sequence: cycle,
        cycle,
        freeze_ticks: now,
        freeze_ns: host_ns,
        channels: [channel(now, 7_000), channel(now, 5_000)],
        flags,
        ..RawSnapshot::default()
    }
}

#[test]
fn a_restarted_device_clock_continues_one_time_line_and_drops_no_row() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    let options = RecorderOptions {
        estimate: 0,
        reference: Some(1),
        cycle_origin: Some(0),
        flush_every: std::time::Duration::ZERO,
    };
    let mut rec = SnapshotRecorder::create(&dir, &meta(), options).unwrap();
    for k in 0..1000u64 {
        rec.record(&snapshot(k, (k + 10) * PERIOD, k * 1_000_000, 0), None);
    }
    // 0.5 s outage (cycles 1000..1499 lost), then the clock and counters start over.
    for k in 1500..2000u64 {
        let flags = if k == 1500 { FLAG_DEVICE_RECONNECTED } else { 0 };
        let now = (k - 1500 + 1) * PERIOD;
        rec.record(&snapshot(k, now, k * 1_000_000, flags), None);
    }
    // Flushed at every row: everything but the last cycle is on disk before finish (the last
    // one's edges wait for a next snapshot, so the flush ends at the cycle before, with them).
    let before_finish = Recording::read(&dir).unwrap();
    assert_eq!(before_finish.cycles.len(), 1499);
    let counts = rec.finish().unwrap();
    assert_eq!(counts.refused(), 0, "{}", counts.summary());
    assert_eq!(counts.clock_restarts, 1);

    let r = Recording::read(&dir).unwrap();
    assert_eq!(r.cycles.len(), 1500, "no row dropped");
    assert_eq!((r.gaps[0].first_missing, r.gaps[0].missing), (1000, 500));
    // Monotonic: the row after the outage lies the host's 501 ms after the one before it.
    let (a, b) = (&r.cycles[999], &r.cycles[1000]);
    assert_eq!(b.t - a.t, 501 * PERIOD);
    assert!(r.cycles.windows(2).all(|w| w[1].t > w[0].t));
    // Each channel's first edge after the restart only gives a count.
    assert_eq!(r.edge_gaps_of(1).count(), 1, "{:?}", r.gap_report());
    assert_eq!(r.edge_gaps_of(2).count(), 1, "{:?}", r.gap_report());
    assert_eq!(b.lost, None, "how many were lost is not known across a restart");
    let after: Vec<_> = r.edges_of(1).filter(|e| e.t > b.t).collect();
    assert!(after.len() > 1000 / 7, "edges continue after the restart");
}
