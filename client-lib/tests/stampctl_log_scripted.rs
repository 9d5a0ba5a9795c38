//! `stampctl log` against scripted raw snapshots (this test publishes them with the
//! daemon's own ports): a gap in the sequence is reported, every transition is written
//! once from the overlapping five-deep registers, and where the device lost transitions the
//! cycle is marked and the recording continues in a new segment.

mod common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{json_output, stampctl_cmd, Sandbox};
use recording::Recording;
use shm_schema::{
    EstimateSample, RawChannel, RawSnapshot, RawStampPair, Stats, FLAG_LOST_STAMPS, STAMP_REGISTERS,
};
use stampd_ipc::DaemonPorts;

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
    let mut ch = RawChannel {
        enabled: 1,
        count: seen.last().map_or(0, |tr| tr.1),
        ..RawChannel::default()
    };
    ch.counter_raw = ch.count as u32;
    for (slot, tr) in seen.iter().rev().take(STAMP_REGISTERS).enumerate() {
        ch.pairs[slot] = RawStampPair {
            count: tr.1 as u32,
            _reserved: 0,
            stamp: tr.0,
        };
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
fn gaps_are_reported_edges_written_once_and_losses_marked_and_split() {
    let sb = Sandbox::new("log-scripted");
    let mut daemon = DaemonPorts::new(&sb.ipc()).unwrap();
    let stats = Stats {
        rate_hz: 1000.0,
        ..Stats::ZERO
    };
    let dir = sb.path("rec");
    let dir_arg = dir.display().to_string();
    // The rate is given: a stats sample sent before the logger connected may never reach it.
    let args = [
        "--out",
        &dir_arg,
        "--gone-after",
        "2",
        "--rate",
        "1000",
        "--json",
    ];
    let mut cmd = stampctl_cmd(&sb, "log", &args);
    let logger = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while daemon.raw_subscribers() == 0 {
        // As a daemon does, every so often: the logger takes the servo rate from these.
        daemon.publish_stats(&stats).unwrap();
        assert!(
            Instant::now() < deadline,
            "the logger did not subscribe in 30 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    daemon.publish_stats(&stats).unwrap();
    let all = transitions();
    for k in (0..CYCLES).filter(|k| !GAP.contains(k)) {
        let raw = snapshot(k, &all);
        let estimate = EstimateSample {
            sequence: k,
            cycle: k,
            freeze_ticks: raw.freeze_ticks,
            position: raw.channels[0].count as f64,
            count: raw.channels[0].count,
            ..EstimateSample::default()
        };
        daemon.publish_estimate(&estimate).unwrap();
        daemon.publish_raw(&raw).unwrap();
        // Paced like a daemon; the raw buffer holds every snapshot, so nothing here depends
        // on the logger keeping up.
        std::thread::sleep(Duration::from_micros(500));
    }
    drop(daemon);
    let out = common::wait_output(logger, Duration::from_secs(60));
    let j = json_output(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);

    assert_eq!(j["end"], "DaemonGone", "{j}");
    assert_eq!(j["gaps"], 1, "{j}");
    assert_eq!(j["missing"], GAP.end - GAP.start, "{j}");
    assert!(stderr.contains("gap: 50 raw snapshots lost"), "{stderr}");
    assert_eq!(j["snapshots"], CYCLES - (GAP.end - GAP.start), "{j}");
    assert_eq!(j["edges_refused"], 0, "{j}");
    // Lost transitions: after the gap (51 happened, five kept) and in the burst.
    assert_eq!(j["lost_cycles"], 2, "{j}");
    let segments = j["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 3, "{j}");

    let starts = [0, GAP.end, BURST];
    let ends = [GAP.start - 1, BURST - 1, CYCLES - 1];
    let mut edges = 0;
    let mut unpaired = 0u64;
    for (i, seg) in segments.iter().enumerate() {
        let rec = Recording::read(std::path::Path::new(seg.as_str().unwrap())).unwrap();
        assert!(rec.gaps.is_empty(), "segment {i}: {:?}", rec.gaps);
        let n = ends[i] - starts[i] + 1;
        assert_eq!(rec.cycles.len() as u64, n, "segment {i}");
        let ch1: Vec<_> = rec.edges_of(1).collect();
        // Each transition once, with its own time stamp.
        for e in &ch1 {
            assert!(
                all.contains(&(e.t, e.count)),
                "segment {i}: {e:?} was never a transition"
            );
        }
        assert!(ch1
            .windows(2)
            .all(|w| w[1].count == w[0].count + 1 && w[1].t > w[0].t));
        assert_eq!(ch1.last().unwrap().count, rec.cycles.last().unwrap().ch1);
        edges += ch1.len();
        let marked: Vec<u64> = rec
            .cycles
            .iter()
            .filter(|c| c.flags.unwrap() & FLAG_LOST_STAMPS != 0)
            .map(|c| c.cycle)
            .collect();
        // A segment after a loss starts with the cycle that lost them (its cycle 0).
        assert_eq!(marked, if i == 0 { vec![] } else { vec![0] }, "segment {i}");
        // Estimates are not lossless (a lagging client loses its oldest): a loaded machine
        // may leave some cycles without one, and the logger must count exactly those.
        unpaired += rec.cycles.iter().filter(|c| c.x_est.is_none()).count() as u64;
    }
    assert_eq!(j["unpaired"], unpaired, "{j}");
    // First segment: every transition after its first freeze. Later ones: the five kept
    // at the loss, then every one.
    let expected = (GAP.start - 1) + (5 + BURST - 1 - GAP.end) + (5 + CYCLES - 1 - BURST);
    assert_eq!(edges as u64, expected);
}
