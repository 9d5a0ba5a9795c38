//! A transition handed over one snapshot late (a stuck newest-stamp register: its stamp is
//! right, but it comes with the next freeze's registers) is written in its place in
//! `edges.csv`'s one time order, not refused behind the other channel's younger rows.

use recorder::{RecorderOptions, SnapshotRecorder};
use recording::{Channel1Meta, Channel2Meta, Meta, Recording, SourceKind};
use shm_schema::{RawChannel, RawSnapshot, RawStampPair};

fn meta() -> Meta {
    let ch1 = Channel1Meta { counts_per_rev: 400, skip: 0 };
    let mut m = Meta::new(20e6, 1000.0, ch1, SourceKind::Stampd);
    m.ch2 = Some(Channel2Meta { counts_per_rev: 400, all_edges: true });
    m
}

/// A channel whose registers hold `(count, stamp)` newest first.
fn channel(newest_first: [(u32, u64); 5]) -> RawChannel {
    let mut ch =
        RawChannel { enabled: 1, count: i64::from(newest_first[0].0), ..RawChannel::default() };
    for (k, (count, stamp)) in newest_first.into_iter().enumerate() {
        ch.pairs[k] = RawStampPair { count, _reserved: 0, stamp };
    }
    ch
}

fn snapshot(cycle: u64, freeze: u64, ch1: RawChannel, ch2: RawChannel) -> RawSnapshot {
    RawSnapshot { cycle, freeze_ticks: freeze, channels: [ch1, ch2], ..RawSnapshot::default() }
}

/// Three snapshots: the first primes; in the second, channel 1's transition into 6 (at
/// 105 000, before the freeze at 120 000) is missing while channel 2's into 6 at 115 000 is
/// there; the third brings channel 1's late transition with its next one.
fn record_late_edge(rec: &mut SnapshotRecorder) {
    let ch1_old = channel([(5, 50_000), (4, 40_000), (3, 30_000), (2, 20_000), (1, 10_000)]);
    let ch1_new = channel([(7, 130_000), (6, 105_000), (5, 50_000), (4, 40_000), (3, 30_000)]);
    let ch2 = |n: u32| {
        let t = |c: u32| {
            if c == 6 {
                115_000
            } else if c == 7 {
                135_000
            } else {
                u64::from(c) * 10_000 + 5_000
            }
        };
        channel(core::array::from_fn(|k| (n - k as u32, t(n - k as u32))))
    };
    rec.record(&snapshot(0, 100_000, ch1_old, ch2(5)), None);
    rec.record(&snapshot(1, 120_000, ch1_old, ch2(6)), None);
    rec.record(&snapshot(2, 140_000, ch1_new, ch2(7)), None);
}

/// A recorder with `options` in a fresh directory, `rec` in the returned one.
fn recorder(options: RecorderOptions) -> (tempfile::TempDir, SnapshotRecorder) {
    let tmp = tempfile::tempdir().unwrap();
    let rec = SnapshotRecorder::create(&tmp.path().join("rec"), &meta(), options).unwrap();
    (tmp, rec)
}

/// A recorder in a fresh directory (`rec` in the returned one) that has recorded
/// [`record_late_edge`]'s three snapshots.
fn recorded_with_a_late_edge() -> (tempfile::TempDir, SnapshotRecorder) {
    let (tmp, mut rec) = recorder(options());
    record_late_edge(&mut rec);
    (tmp, rec)
}

fn options() -> RecorderOptions {
    RecorderOptions {
        estimate: 0,
        reference: Some(1),
        cycle_origin: Some(0),
        flush_every: recorder::FLUSH_EVERY,
    }
}

const IN_ORDER: [(u64, u8, i64, bool); 4] = [
    (105_000, 1, 6, false),
    (115_000, 2, 6, false),
    (130_000, 1, 7, false),
    (135_000, 2, 7, false),
];

fn edges(dir: &std::path::Path) -> Vec<(u64, u8, i64, bool)> {
    let back = Recording::read(dir).unwrap();
    back.edges.iter().map(|e| (e.t, e.ch, e.count, e.gap)).collect()
}

#[test]
fn a_channel_1_edge_one_snapshot_late_is_written_in_time_order_not_refused() {
    let (tmp, rec) = recorded_with_a_late_edge();
    let dir = tmp.path().join("rec");
    let counts = rec.finish().unwrap();
    assert_eq!((counts.refused_edges, counts.edges), (0, 4), "{}", counts.summary());
    assert_eq!(counts.edge_gaps, [0, 0]);
    assert_eq!(edges(&dir), IN_ORDER);
}

#[test]
fn a_recorder_dropped_without_finish_still_writes_the_edges_it_held() {
    let (tmp, rec) = recorded_with_a_late_edge();
    let dir = tmp.path().join("rec");
    drop(rec);
    assert_eq!(edges(&dir), IN_ORDER);
}

#[test]
fn an_explicit_flush_writes_the_held_edges() {
    let (tmp, mut rec) = recorded_with_a_late_edge();
    let dir = tmp.path().join("rec");
    rec.flush();
    assert_eq!(rec.counts().edges, 4);
    assert_eq!(edges(&dir), IN_ORDER);
    rec.finish().unwrap();
}

/// A device outage after a snapshot: the flush interval's flush (a cycle without rows) puts
/// the held edges on disk with the last row, so a recorder killed during the outage keeps
/// the transitions its last row counted.
#[test]
fn a_flush_during_a_device_outage_writes_the_held_edges() {
    let (tmp, mut rec) =
        recorder(RecorderOptions { flush_every: std::time::Duration::ZERO, ..options() });
    let dir = tmp.path().join("rec");
    record_late_edge(&mut rec);
    rec.device_error();
    assert_eq!(edges(&dir), IN_ORDER);
    rec.finish().unwrap();
}

/// A transition two snapshots late is older than a row already written: it is refused,
/// counted with its reason, and channel 1's next row says that transitions are missing.
#[test]
fn a_transition_two_snapshots_late_is_refused_counted_and_marked() {
    let (tmp, mut rec) = recorder(options());
    let dir = tmp.path().join("rec");
    let ch1_old = channel([(5, 50_000), (4, 40_000), (3, 30_000), (2, 20_000), (1, 10_000)]);
    let ch1_new = channel([(7, 150_000), (6, 105_000), (5, 50_000), (4, 40_000), (3, 30_000)]);
    let ch2_old = channel([(5, 55_000), (4, 45_000), (3, 35_000), (2, 25_000), (1, 15_000)]);
    let ch2_new = channel([(6, 115_000), (5, 55_000), (4, 45_000), (3, 35_000), (2, 25_000)]);
    rec.record(&snapshot(0, 100_000, ch1_old, ch2_old), None);
    rec.record(&snapshot(1, 120_000, ch1_old, ch2_new), None);
    rec.record(&snapshot(2, 140_000, ch1_old, ch2_new), None);
    rec.record(&snapshot(3, 160_000, ch1_new, ch2_new), None);
    let counts = rec.finish().unwrap();
    assert_eq!((counts.refused_edges, counts.edges), (1, 2), "{}", counts.summary());
    assert!(counts.first_refusal.as_deref().is_some_and(|r| r.contains("105000")), "{counts:?}");
    assert_eq!(counts.edge_gaps, [1, 0]);
    assert_eq!(edges(&dir), [(115_000, 2, 6, false), (150_000, 1, 7, true)]);
}
