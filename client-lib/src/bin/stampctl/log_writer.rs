//! The logger's writer thread: pairs, decodes and writes each cycle of `stampctl log`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use recording::{
    AnalogSample, AnalogWriter, Channel1Meta, Channel2Meta, Cycle, CycleColumns, Meta,
    RecordingWriter, SourceKind,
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
#[derive(Debug, Default, Clone)]
pub struct Written {
    /// Rows of cycles.csv.
    pub cycles: u64,
    /// Rows of edges.csv.
    pub edges: u64,
    /// Cycles in which a channel lost transitions (marked `FLAG_LOST_STAMPS`).
    pub lost_cycles: u64,
    /// Cycles left out because the device failed in them (no measurement).
    pub device_error_cycles: u64,
    /// Edges the recording format refused (none unless the device misbehaves: a loss on
    /// channel 1 starts a new segment instead).
    pub edges_refused: u64,
    /// The recording directories written: the first is `--out`; each loss of channel-1
    /// transitions starts the next, `<out>.1`, `<out>.2`, ...
    pub segments: Vec<PathBuf>,
}

/// The recording being written and where the next segment goes.
struct Segment {
    dir: PathBuf,
    writer: RecordingWriter,
    /// `analog.csv`, from the first cycle whose estimate says the daemon's analog input is
    /// enabled (the raw snapshot carries the ADC codes but not whether they mean anything).
    analog: Option<AnalogWriter>,
    /// The daemon cycle of the segment's cycle 0.
    first_cycle: u64,
    has_ch2: bool,
}

impl Segment {
    /// Hands the rows written so far to the OS.
    fn flush(&mut self) -> anyhow::Result<()> {
        self.writer.flush()?;
        if let Some(a) = self.analog.as_mut() {
            a.flush()?;
        }
        Ok(())
    }

    /// Flushes, syncs and closes the segment's files.
    fn finish(self) -> anyhow::Result<()> {
        self.writer.finish()?;
        if let Some(a) = self.analog {
            a.finish()?;
        }
        Ok(())
    }

    /// Appends the cycle's ADC codes to `analog.csv` when the daemon's analog input is on.
    fn write_analog(&mut self, m: &Message, cycle: u64) -> anyhow::Result<()> {
        if self.analog.is_none() && m.estimate.is_some_and(|e| e.analog_enabled != 0) {
            self.analog = Some(AnalogWriter::create(&self.dir)?);
        }
        if let Some(a) = self.analog.as_mut() {
            a.write(&AnalogSample {
                cycle,
                t: m.raw.freeze_ticks,
                adc_a: m.raw.adc_raw[0],
                adc_b: m.raw.adc_raw[1],
            })?;
        }
        Ok(())
    }
}

/// Writes every message until the channel closes, then finishes the recording. Nothing is
/// created before the first message (so meta.toml describes the daemon's actual channels).
pub fn run(setup: LogSetup, rx: Receiver<Message>) -> anyhow::Result<Written> {
    let mut written = Written::default();
    let Ok(first) = rx.recv() else {
        anyhow::bail!("no raw snapshot arrived: nothing recorded");
    };
    let mut segment = open_segment(&setup, &first.raw, &mut written)?;
    let mut decoder = SnapshotDecoder::new();
    let mut last_flush = Instant::now();
    for m in std::iter::once(first).chain(rx.iter()) {
        write_one(&setup, &mut segment, &mut decoder, &m, &mut written)?;
        if last_flush.elapsed() >= FLUSH_EVERY {
            segment.flush()?;
            last_flush = Instant::now();
        }
    }
    segment.finish()?;
    Ok(written)
}

/// Creates the next recording directory, starting at `raw`'s cycle.
fn open_segment(
    setup: &LogSetup,
    raw: &RawSnapshot,
    written: &mut Written,
) -> anyhow::Result<Segment> {
    let n = written.segments.len();
    let dir = if n == 0 {
        setup.dir.clone()
    } else {
        PathBuf::from(format!("{}.{n}", setup.dir.display()))
    };
    let has_ch2 = raw.channels[1].enabled != 0;
    let mut meta = meta(setup, raw);
    meta.source
        .extra
        .insert("segment".into(), (n as i64).into());
    let writer = RecordingWriter::create(&dir, &meta, columns(has_ch2))?;
    written.segments.push(dir.clone());
    Ok(Segment {
        dir,
        writer,
        analog: None,
        first_cycle: raw.cycle,
        has_ch2,
    })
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
    setup: &LogSetup,
    segment: &mut Segment,
    decoder: &mut SnapshotDecoder,
    m: &Message,
    written: &mut Written,
) -> anyhow::Result<()> {
    let raw = &m.raw;
    if raw.flags & FLAG_DEVICE_ERROR != 0 {
        written.device_error_cycles += 1;
        return Ok(());
    }
    let decoded = decoder.decode(raw)?;
    if decoded.lost[0] {
        // Channel 1 stores every transition: lost ones would be a count jump, which the
        // format forbids. The recording ends at the previous cycle and the next one starts
        // here (its first edge only gives the starting count again).
        let next = open_segment(setup, raw, written)?;
        let done = std::mem::replace(segment, next);
        done.finish()?;
        eprintln!(
            "stampctl log: channel 1 lost transitions at cycle {}: continuing in {}",
            raw.cycle,
            written
                .segments
                .last()
                .map_or(String::new(), |d| d.display().to_string())
        );
    }
    let (writer, first_cycle, has_ch2) =
        (&mut segment.writer, segment.first_cycle, segment.has_ch2);
    for edge in decoded.edges() {
        match writer.write_edge(edge) {
            Ok(()) => written.edges += 1,
            Err(e) => {
                if written.edges_refused == 0 {
                    eprintln!("stampctl log: an edge was refused (reported once): {e}");
                }
                written.edges_refused += 1;
            }
        }
    }
    let lost = decoded.lost.iter().any(|&l| l);
    let mut flags = m.estimate.map_or(raw.flags, |e| e.flags);
    if lost {
        flags |= FLAG_LOST_STAMPS;
        written.lost_cycles += 1;
    }
    let e = m.estimate;
    // A recording starts at cycle 0: cycles count from the first one recorded.
    let cycle = raw.cycle - first_cycle;
    writer.write_cycle(Cycle {
        cycle,
        t: raw.freeze_ticks,
        ch1: raw.channels[0].count,
        ch2: has_ch2.then_some(raw.channels[1].count),
        u: Some(raw.dac_volts),
        x_est: e.map(|e| e.position),
        v_est: e.map(|e| e.velocity),
        a_est: e.map(|e| e.acceleration),
        flags: Some(flags),
        lost: None,
    })?;
    segment.write_analog(m, cycle)?;
    written.cycles += 1;
    Ok(())
}

/// Prints what a logger run did.
pub fn print_summary(dir: &Path, r: &Received, w: &Written, json: bool) {
    let segments: Vec<String> = w.segments.iter().map(|d| d.display().to_string()).collect();
    if json {
        let j = serde_json::json!({
            "dir": dir.display().to_string(),
            "segments": segments,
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
    if segments.len() > 1 {
        println!(
            "  channel 1 lost transitions: {} segments: {}",
            segments.len(),
            segments.join(", ")
        );
    }
}
