//! The logger's writer thread: each cycle of `stampctl log` through the one recorder
//! ([`SnapshotRecorder`], the same code as the daemon's `[record]`).

use std::path::{Path, PathBuf};

use crossbeam_channel::Receiver;
use recorder::{RecorderCounts, RecorderOptions, SnapshotRecorder, FLUSH_EVERY};
use recording::{Channel1Meta, Channel2Meta, Meta, SourceKind};
use shm_schema::{EstimateSample, RawSnapshot, Units, TRIGGER_SKIP};

use crate::log::Received;

/// One cycle from the receiver.
#[derive(Debug, Clone, Copy)]
pub struct Message {
    /// The raw snapshot.
    pub raw: RawSnapshot,
    /// Its estimate, when it was received.
    pub estimate: Option<EstimateSample>,
}

/// What the writer needs to know before the first row.
#[derive(Debug, Clone)]
pub struct LogSetup {
    /// The recording directory.
    pub dir: PathBuf,
    /// Device stamp clock, Hz.
    pub clock_hz: f64,
    /// Servo rate, Hz.
    pub servo_hz: f64,
    /// Channel 1 counts per revolution.
    pub ch1_counts_per_rev: u32,
    /// Channel 2 counts per revolution.
    pub ch2_counts_per_rev: u32,
    /// The daemon's prefix, noted in `[source]`.
    pub prefix: String,
    /// The daemon's units, noted in `[source]` (the rows stay in counts).
    pub units: Units,
}

/// Writes every message until the channel closes, then finishes the recording: one directory
/// for the whole run, whatever was lost on the way. Nothing is created before the first
/// message (so meta.toml describes the daemon's actual channels).
pub fn run(setup: LogSetup, rx: Receiver<Message>) -> anyhow::Result<RecorderCounts> {
    let Ok(first) = rx.recv() else {
        anyhow::bail!("no raw snapshot arrived: nothing recorded");
    };
    let has_ch2 = first.raw.channels[1].enabled != 0;
    let options = RecorderOptions {
        estimate: 0,
        reference: has_ch2.then_some(1),
        // The logger joins a running daemon: its first snapshot is cycle 0.
        cycle_origin: None,
        flush_every: FLUSH_EVERY,
    };
    let mut rec = SnapshotRecorder::create(&setup.dir, &meta(&setup, &first.raw), options)?;
    for m in std::iter::once(first).chain(rx.iter()) {
        rec.record(&m.raw, m.estimate.as_ref());
    }
    Ok(rec.finish()?)
}

fn meta(setup: &LogSetup, first: &RawSnapshot) -> Meta {
    let ch = &first.channels[0];
    let skip = if ch.trigger_mode == TRIGGER_SKIP {
        u32::from(ch.skip_delay)
    } else {
        0
    };
    let ch1 = Channel1Meta {
        counts_per_rev: setup.ch1_counts_per_rev,
        skip,
    };
    let mut meta = Meta::new(setup.clock_hz, setup.servo_hz, ch1, SourceKind::Stampd);
    if first.channels[1].enabled != 0 {
        // A fast reference outruns the five registers: only some of its transitions are kept.
        meta.ch2 = Some(Channel2Meta {
            counts_per_rev: setup.ch2_counts_per_rev,
            all_edges: false,
        });
    }
    let extra = &mut meta.source.extra;
    extra.insert("writer".into(), "stampctl log".into());
    extra.insert("prefix".into(), setup.prefix.clone().into());
    extra.insert("first_cycle".into(), (first.cycle as i64).into());
    recorder::note_units(&mut meta.source, &setup.units);
    meta
}

/// Prints what a logger run did.
pub fn print_summary(dir: &Path, r: &Received, w: &RecorderCounts, json: bool) {
    if json {
        let j = serde_json::json!({
            "dir": dir.display().to_string(),
            "end": format!("{:?}", r.end),
            "snapshots": r.snapshots,
            "gaps": r.gaps,
            "missing": r.missing,
            "unpaired": r.unpaired,
            "skipped_by_daemon": r.skipped_by_daemon,
            "before_start": r.before_start,
            "cycles": w.cycles,
            "edges": w.edges,
            "cycle_gaps": w.cycle_gaps,
            "lost_cycles": w.lost_cycles,
            "lost_transition_cycles": w.lost_transition_cycles,
            "edge_gaps_ch1": w.edge_gaps[0],
            "edge_gaps_ch2": w.edge_gaps[1],
            "clock_restarts": w.clock_restarts,
            "undecodable": w.undecodable,
            "refused_cycles": w.refused_cycles,
            "refused_edges": w.refused_edges,
            "refused_analog": w.refused_analog,
            "first_refusal": w.first_refusal,
        });
        println!("{j}");
        return;
    }
    println!(
        "stampctl log: {} cycles and {} edges in {} (ended: {:?})",
        w.cycles,
        w.edges,
        dir.display(),
        r.end
    );
    println!(
        "  {} snapshots received; {} lost by the logger in {} gaps; {} cycles without a \
         snapshot from the daemon (overruns, device errors); {} rows without their estimate",
        r.snapshots, r.missing, r.gaps, r.skipped_by_daemon, r.unpaired
    );
    println!("  {}", w.summary());
}
