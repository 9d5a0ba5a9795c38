//! The logger's writer thread: each cycle of `stampctl log` through the one recorder
//! (`recorder::SnapshotRecorder`, the same code as the daemon's `[record]`).

use std::path::Path;

use crossbeam_channel::Receiver;
pub use recorder::LogSetup;
use recorder::RecorderCounts;
use shm_schema::{EstimateSample, RawSnapshot};

use crate::log::Received;

/// One cycle from the receiver.
#[derive(Debug, Clone, Copy)]
pub struct Message {
    /// The raw snapshot.
    pub raw: RawSnapshot,
    /// Its estimate, when it was received.
    pub estimate: Option<EstimateSample>,
}

/// Writes every message until the channel closes, then finishes the recording: one directory
/// for the whole run, whatever was lost on the way. Nothing is created before the first
/// message (so meta.toml describes the daemon's actual channels).
pub fn run(setup: LogSetup, rx: Receiver<Message>) -> anyhow::Result<RecorderCounts> {
    let Ok(first) = rx.recv() else {
        anyhow::bail!("no raw snapshot arrived: nothing recorded");
    };
    let mut rec = setup.create(&first.raw)?;
    for m in std::iter::once(first).chain(rx.iter()) {
        rec.record(&m.raw, m.estimate.as_ref());
    }
    Ok(rec.finish()?)
}

/// Prints what a logger run did.
pub fn print_summary(dir: &Path, received: &Received, w: &RecorderCounts, json: bool) {
    let r = &received.counts;
    if json {
        let j = serde_json::json!({
            "dir": dir.display().to_string(),
            "end": format!("{:?}", received.end),
            "snapshots": r.snapshots,
            "gaps": r.gaps,
            "missing": r.missing,
            "unpaired": r.unpaired,
            "skipped_by_daemon": r.skipped_by_daemon,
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
        received.end
    );
    println!(
        "  {} snapshots received; {} lost by the logger in {} gaps; {} cycles without a \
         snapshot from the daemon (overruns, device errors); {} rows without their estimate",
        r.snapshots, r.missing, r.gaps, r.skipped_by_daemon, r.unpaired
    );
    println!("  {}", w.summary());
}
