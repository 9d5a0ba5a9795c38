//! `stampctl log` against scripted raw snapshots (this test publishes them with the
//! daemon's own ports): a gap in the sequence is reported, every transition is written
//! once from the overlapping five-deep registers, and where the device lost transitions the
//! cycle is marked, the next edge carries `gap = 1`, and the recording continues in the same
//! directory.

use crate::harness::{json_output, log_scripted, Sandbox};
use recording::Recording;
use shm_schema::{
    EstimateSample, RawChannel, RawSnapshot, RawStampPair, FLAG_LOST_STAMPS, STAMP_REGISTERS,
};

/// Ticks per cycle (1 kHz at 20 MHz).
const PERIOD: u64 = 20_000;
/// Cycles published.
const CYCLES: u64 = 400;
/// Cycles 100..150 are never published: a gap of 50.
const GAP: std::ops::Range<u64> = 100..150;
/// Between the freezes of cycles 299 and 300, seven transitions: two more than the
/// registers keep.
const BURST: u64 = 300;

/// Every transition (t, count after it): one per cycle, seven before cycle `BURST`.
fn transitions() -> Vec<(u64, i64)> {
    let mut out = Vec::new();
    let mut count = 0;
    for k in 0..CYCLES {
        let n = if k == BURST { 7 } else { 1 };
        for i in 0..n {
            // Inside (freeze k-1, freeze k]: freeze k is at PERIOD·(k+1).
            let t = PERIOD * k + PERIOD / 2 + i * (PERIOD / 16);
            count += 1;
            out.push((t, count));
        }
    }
    out
}

/// The snapshot of cycle `k`: channel 1's five newest transitions up to its freeze.
fn snapshot(k: u64, all: &[(u64, i64)]) -> RawSnapshot {
    let freeze = PERIOD * (k + 1);
    let seen: Vec<_> = all.iter().filter(|(t, _)| *t <= freeze).collect();
    let mut ch =
        RawChannel { enabled: 1, count: seen.last().map_or(0, |tr| tr.1), ..RawChannel::default() };
    ch.counter_raw = ch.count as u32;
    for (slot, tr) in seen.iter().rev().take(STAMP_REGISTERS).enumerate() {
        ch.pairs[slot] = RawStampPair { count: tr.1 as u32, _reserved: 0, stamp: tr.0 };
    }
    RawSnapshot {
        sequence: k,
        cycle: k,
        freeze_ticks: freeze,
        channels: [ch, RawChannel::default()],
        ..RawSnapshot::default()
    }
}

#[test]
fn gaps_are_reported_edges_written_once_and_losses_marked_in_one_recording() {
    let sb = Sandbox::new("log-scripted");
    let all = transitions();
    let cycles = (0..CYCLES).filter(|k| !GAP.contains(k)).map(|k| {
        let raw = snapshot(k, &all);
        let estimate = EstimateSample {
            sequence: k,
            cycle: k,
            freeze_ticks: raw.freeze_ticks,
            position: raw.channels[0].count as f64,
            count: raw.channels[0].count,
            ..EstimateSample::default()
        };
        (estimate, raw)
    });
    let (_, out) = log_scripted(&sb, cycles);
    let j = json_output(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);

    assert_eq!(j["end"], "DaemonGone", "{j}");
    assert_eq!(j["gaps"], 1, "{j}");
    assert_eq!(j["missing"], GAP.end - GAP.start, "{j}");
    assert!(stderr.contains("gap: 50 raw snapshots lost"), "{stderr}");
    // Every snapshot published but those of the gap, from the first.
    assert_eq!(j["snapshots"], CYCLES - (GAP.end - GAP.start), "{j}");
    assert_eq!(j["refused_edges"], 0, "{j}");
    assert_eq!(j["refused_cycles"], 0, "{j}");
    // Lost transitions: after the gap (51 happened, five kept) and in the burst.
    assert_eq!(j["lost_transition_cycles"], 2, "{j}");
    assert_eq!(j["edge_gaps_ch1"], 2, "{j}");
    assert_eq!(j["lost_cycles"], GAP.end - GAP.start, "{j}");

    // One directory: the cycle gap reported, every published cycle present.
    let dir = sb.path("rec");
    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles.len() as u64, CYCLES - (GAP.end - GAP.start));
    assert_eq!(rec.gaps.len(), 1);
    assert_eq!((rec.gaps[0].first_missing, rec.gaps[0].missing), (GAP.start, 50));
    let ch1: Vec<_> = rec.edges_of(1).collect();
    // Each transition once, with its own time stamp.
    for e in &ch1 {
        assert!(all.contains(&(e.t, e.count)), "{e:?} was never a transition");
    }
    // Consecutive, except the two rows marked as after lost transitions.
    for w in ch1.windows(2) {
        assert!(w[1].t > w[0].t);
        assert!(w[1].gap || w[1].count == w[0].count + 1, "{w:?}");
    }
    let gaps: Vec<(u64, u64)> = rec.edge_gaps_of(1).map(|g| (g.min_lost(), g.after.0)).collect();
    // After the gap: 51 transitions happened between the stored ones, 5 kept: 46 lost; the
    // burst: 7 happened, 5 kept, 2 lost.
    assert_eq!(gaps.iter().map(|g| g.0).collect::<Vec<_>>(), [46, 2], "{gaps:?}");
    assert_eq!(ch1.last().unwrap().count, rec.cycles.last().unwrap().ch1);
    let marked: Vec<u64> = rec
        .cycles
        .iter()
        .filter(|c| c.flags.unwrap() & FLAG_LOST_STAMPS != 0)
        .map(|c| c.cycle)
        .collect();
    assert_eq!(marked, [GAP.end, BURST]);
    let lost: Vec<Option<u64>> = [GAP.end, BURST]
        .iter()
        .map(|k| rec.cycles.iter().find(|c| c.cycle == *k).unwrap().lost)
        .collect();
    assert_eq!(lost, [Some(46), Some(2)]);
    let unpaired = rec.cycles.iter().filter(|c| c.x_est.is_none()).count() as u64;
    assert_eq!(j["unpaired"], unpaired, "{j}");
    // Every transition after the first freeze, except those lost in the gap and the burst.
    let expected = (GAP.start - 1) + (5 + BURST - 1 - GAP.end) + (5 + CYCLES - 1 - BURST);
    assert_eq!(ch1.len() as u64, expected);
}
