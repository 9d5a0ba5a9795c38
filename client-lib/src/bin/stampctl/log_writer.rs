//! The logger's writer thread: pairs, decodes and writes each cycle of `stampctl log`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, Meta, RecordingWriter, SourceKind,
};
use shm_schema::{EstimateSample, RawSnapshot, FLAG_DEVICE_ERROR, FLAG_LOST_STAMPS, TRIGGER_SKIP};

use crate::log::Received;
use crate::snapshot_decoder::SnapshotDecoder;

/// How often rows are handed to the OS (a crash loses at most this much).
const FLUSH_EVERY: Duration = Duration::from_millis(500);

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
}

/// What the writer wrote.
#[derive(Debug, Default, Clone, Copy)]
pub struct Written {
    /// Rows of cycles.csv.
    pub cycles: u64,
    /// Rows of edges.csv.
    pub edges: u64,
    /// Cycles in which a channel lost transitions (marked `FLAG_LOST_STAMPS`).
    pub lost_cycles: u64,
    /// Cycles left out because the device failed in them (no measurement).
    pub device_error_cycles: u64,
    /// Edges the recording format refused (count jumps after lost transitions on channel 1).
    pub edges_refused: u64,
}

/// Writes every message until the channel closes, then finishes the recording. Nothing is
/// created before the first message (so meta.toml describes the daemon's actual channels).
pub fn run(setup: LogSetup, rx: Receiver<Message>) -> anyhow::Result<Written> {
    let mut written = Written::default();
    let Ok(first) = rx.recv() else {
        anyhow::bail!("no raw snapshot arrived: nothing recorded");
    };
    let has_ch2 = first.raw.channels[1].enabled != 0;
    let mut writer =
        RecordingWriter::create(&setup.dir, &meta(&setup, &first.raw), columns(has_ch2))?;
    let mut decoder = SnapshotDecoder::new();
    let first_cycle = first.raw.cycle;
    let mut last_flush = Instant::now();
    for m in std::iter::once(first).chain(rx.iter()) {
        write_one(
            &mut writer,
            &mut decoder,
            &m,
            first_cycle,
            has_ch2,
            &mut written,
        )?;
        if last_flush.elapsed() >= FLUSH_EVERY {
            writer.flush()?;
            last_flush = Instant::now();
        }
    }
    writer.finish()?;
    Ok(written)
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
    meta
}

fn columns(has_ch2: bool) -> CycleColumns {
    CycleColumns {
        ch2: has_ch2,
        ..CycleColumns::ALL
    }
}

fn write_one(
    writer: &mut RecordingWriter,
    decoder: &mut SnapshotDecoder,
    m: &Message,
    first_cycle: u64,
    has_ch2: bool,
    written: &mut Written,
) -> anyhow::Result<()> {
    let raw = &m.raw;
    if raw.flags & FLAG_DEVICE_ERROR != 0 {
        written.device_error_cycles += 1;
        return Ok(());
    }
    let decoded = decoder.decode(raw)?;
    for edge in decoded.edges() {
        match writer.write_edge(edge) {
            Ok(()) => written.edges += 1,
            Err(_) => written.edges_refused += 1,
        }
    }
    let lost = decoded.lost.iter().any(|&l| l);
    let mut flags = m.estimate.map_or(raw.flags, |e| e.flags);
    if lost {
        flags |= FLAG_LOST_STAMPS;
        written.lost_cycles += 1;
    }
    let e = m.estimate;
    writer.write_cycle(Cycle {
        // A recording starts at cycle 0: cycles count from the first one recorded.
        cycle: raw.cycle - first_cycle,
        t: raw.freeze_ticks,
        ch1: raw.channels[0].count,
        ch2: has_ch2.then_some(raw.channels[1].count),
        u: Some(raw.dac_volts),
        x_est: e.map(|e| e.position),
        v_est: e.map(|e| e.velocity),
        a_est: e.map(|e| e.acceleration),
        flags: Some(flags),
    })?;
    written.cycles += 1;
    Ok(())
}

/// Prints what a logger run did.
pub fn print_summary(dir: &Path, r: &Received, w: &Written, json: bool) {
    if json {
        let j = serde_json::json!({
            "dir": dir.display().to_string(),
            "end": format!("{:?}", r.end),
            "snapshots": r.snapshots,
            "gaps": r.gaps,
            "missing": r.missing,
            "unpaired": r.unpaired,
            "cycles": w.cycles,
            "edges": w.edges,
            "edges_refused": w.edges_refused,
            "lost_cycles": w.lost_cycles,
            "device_error_cycles": w.device_error_cycles,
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
        "  {} snapshots received, {} gaps ({} lost), {} without their estimate",
        r.snapshots, r.gaps, r.missing, r.unpaired
    );
    println!(
        "  {} cycles with lost transitions, {} device-error cycles left out, {} edges refused",
        w.lost_cycles, w.device_error_cycles, w.edges_refused
    );
}
