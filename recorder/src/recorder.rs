//! [`SnapshotRecorder`]: raw snapshots (and their estimates) into a recording.

use std::path::Path;
use std::time::{Duration, Instant};

use recording::{
    AnalogSample, AnalogWriter, Cycle, CycleColumns, EdgeRow, Meta, RecordingError, RecordingWriter,
};
use shm_schema::{EstimateSample, RawSnapshot, FLAG_LOST_STAMPS, RAW_CHANNELS};

use crate::{EdgeWindow, RecorderCounts, SnapshotDecoder, TimeLine};

/// How often rows are handed to the OS by default, in recorded time: a killed recorder loses
/// at most this much of the recording, plus its last cycle (whose transitions wait for the
/// next snapshot, see [`SnapshotRecorder`]).
pub const FLUSH_EVERY: Duration = Duration::from_millis(200);

/// Which device channels become the recording's channels, and how cycles are numbered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecorderOptions {
    /// Device channel (0 or 1) recorded as channel 1, the estimated one.
    pub estimate: usize,
    /// Device channel recorded as channel 2 (the reference), if any; the meta must then have
    /// a `[ch2]`.
    pub reference: Option<usize>,
    /// The daemon cycle written as cycle 0: `Some(0)` for a recording of the whole run (the
    /// daemon's own), `None` for the first snapshot's cycle (a logger that joins later).
    pub cycle_origin: Option<u64>,
    /// Rows are handed to the OS whenever the recording's `t` has advanced this much since
    /// the last flush (recorded time, so the bound on what a `kill -9` loses, this plus one
    /// cycle, holds the same on the virtual clock), and by the wall clock in cycles without a
    /// device (no rows, no `t`; the held transitions then go too).
    pub flush_every: Duration,
}

/// What became of one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Recorded {
    /// Its row of `cycles.csv` (cycle number and `t` as written).
    Row(Cycle),
    /// Its row could not be written (counted).
    Refused,
}

/// Turns the daemon's raw snapshots into a `stampd-recording/1`, the same way for the daemon's
/// `[record]` and for `stampctl log`: the five-deep registers decoded without duplicates, both
/// channels' transitions, losses marked (`gap = 1` on the row after lost transitions, `lost`
/// per cycle, cycle gaps left as gaps), a device clock that restarts continued on one
/// monotonic time line, and every row that cannot be written counted, never fatal.
///
/// `edges.csv` is one time order across both channels, and a device may hand a transition
/// over one snapshot late (its stamp right, but read with the next freeze's registers). So a
/// snapshot's edges younger than the previous freeze wait in an [`EdgeWindow`] until the next
/// snapshot, merged with its edges in time order: a transition up to one snapshot late is
/// written in its place; only one older than rows already written is refused (counted, and the
/// channel's next row marked `gap = 1`). The periodic flush hands over the rows up to the
/// previous freeze with the cycles up to it; [`SnapshotRecorder::flush`], `finish` and drop
/// write the held rows too.
#[derive(Debug)]
pub struct SnapshotRecorder {
    writer: RecordingWriter,
    analog: Option<AnalogWriter>,
    decoder: SnapshotDecoder,
    time: TimeLine,
    options: RecorderOptions,
    clock_hz: f64,
    origin: Option<u64>,
    last_cycle: Option<u64>,
    last_flush: Instant,
    /// [`RecorderOptions::flush_every`] in ticks of the device clock.
    flush_ticks: u64,
    /// `t` of the newest row, and of the newest row at the last flush.
    last_t: Option<u64>,
    flushed_t: Option<u64>,
    flushes: u64,
    counts: RecorderCounts,
    /// Per recording channel: the last count written, and the largest step the format
    /// allows to the next row without a gap (`None`: any).
    last_count: [Option<i64>; 2],
    /// Per recording channel: a row of it was refused, so its next written row is marked.
    refused_before: [bool; 2],
    max_step: [Option<u64>; 2],
    /// Rows of (`cycles.csv`, `edges.csv`, `analog.csv`) accepted and then lost in a failed
    /// write, as far as the counts already say so.
    lost_seen: (u64, u64, u64),
    /// Edges not yet written: those younger than `last_freeze`.
    window: EdgeWindow,
    /// `t` of the previous snapshot's freeze (its row's `t`).
    last_freeze: Option<u64>,
}

impl SnapshotRecorder {
    /// Creates the recording `dir` (which must not exist) with `meta`; `cycles.csv` gets every
    /// column (`ch2` with a reference).
    pub fn create(
        dir: &Path,
        meta: &Meta,
        options: RecorderOptions,
    ) -> Result<Self, RecordingError> {
        let columns = CycleColumns { ch2: options.reference.is_some(), ..CycleColumns::ALL };
        Ok(Self {
            writer: RecordingWriter::create(dir, meta, columns)?,
            analog: None,
            decoder: SnapshotDecoder::new(),
            time: TimeLine::new(),
            options,
            clock_hz: meta.clock_hz,
            origin: options.cycle_origin,
            last_cycle: None,
            last_flush: Instant::now(),
            flush_ticks: (options.flush_every.as_secs_f64() * meta.clock_hz) as u64,
            last_t: None,
            flushed_t: None,
            flushes: 0,
            counts: RecorderCounts::default(),
            last_count: [None, None],
            refused_before: [false, false],
            max_step: [Some(meta.ch1.max_jump()), meta.ch2.and_then(|c| c.all_edges.then_some(1))],
            lost_seen: (0, 0, 0),
            window: EdgeWindow::new(),
            last_freeze: None,
        })
    }

    /// The recording directory.
    pub fn dir(&self) -> &Path {
        self.writer.dir()
    }

    /// What was written so far (edges held in the window are not yet among them).
    pub fn counts(&self) -> &RecorderCounts {
        &self.counts
    }

    /// Notes a cycle in which the device failed: it has no snapshot, so no row.
    pub fn device_error(&mut self) {
        self.counts.device_error_cycles += 1;
        self.flush_if_due();
    }

    /// Notes `cycles` cycles whose snapshots never reached the recorder (its feed dropped
    /// them): rows that could not be written, counted with `why`. They are also a gap in
    /// `cycle`, as every missing cycle is.
    pub fn not_received(&mut self, cycles: u64, why: &str) {
        self.counts.refused_cycles += cycles;
        self.counts.first_refusal.get_or_insert_with(|| why.to_string());
    }

    /// Flushes when the last flush is [`RecorderOptions::flush_every`] ago by the wall clock
    /// (what a cycle without rows does, a device outage for one; rows flush by their own
    /// time). The held edges are written first: without a next snapshot they would wait, and
    /// a killed recorder would keep the last cycle's row without its transitions. (A
    /// transition the device then hands over late is refused, counted and marked.)
    pub fn flush_if_due(&mut self) {
        if self.last_flush.elapsed() >= self.options.flush_every {
            self.write_edges_until(None);
            self.flush_files();
        }
    }

    /// Flushes when the recording's time `t` (the newest row's) is
    /// [`RecorderOptions::flush_every`] past the newest row of the last flush.
    fn flush_if_due_at(&mut self, t: u64) {
        self.last_t = Some(t);
        let flushed = *self.flushed_t.get_or_insert(t);
        if t.saturating_sub(flushed) >= self.flush_ticks {
            self.flush_files();
        }
    }

    /// How many times rows were handed to the OS (a writer beside the recording follows it).
    pub fn flushes(&self) -> u64 {
        self.flushes
    }

    /// Records one snapshot with its estimate (same cycle) when there is one. Row errors are
    /// counted, not returned: a recording goes on after a refused row.
    pub fn record(&mut self, raw: &RawSnapshot, estimate: Option<&EstimateSample>) -> Recorded {
        let origin = *self.origin.get_or_insert(raw.cycle);
        let Some(cycle) = raw.cycle.checked_sub(origin) else {
            self.refuse_cycle(format!("cycle {} is before cycle 0 ({origin})", raw.cycle));
            return Recorded::Refused;
        };
        if self.last_cycle.is_some_and(|last| cycle <= last) {
            self.refuse_cycle(format!("cycle {} does not follow {:?}", cycle, self.last_cycle));
            return Recorded::Refused;
        }
        self.count_cycle_gap(cycle);
        let restarted = self.time.freeze(raw.freeze_ticks, raw.freeze_ns, self.clock_hz);
        if restarted {
            self.counts.clock_restarts += 1;
        }
        if restarted {
            // The registers' stamps are on the new clock: the overlap with what was seen
            // cannot be told, so the decoder primes again and the next rows are gaps. A
            // reconnect whose clock ran on needs nothing: the registers tell whether
            // transitions were lost during the outage, exactly as after any missed cycle.
            self.decoder.restart();
        }
        let lost = self.hold_edges(raw);
        self.write_edges_until(self.last_freeze);
        if let Some(t) = self.last_freeze {
            // The files then end at the previous cycle's row and every edge up to its freeze.
            self.flush_if_due_at(t);
        }
        let row = self.cycle_row(cycle, raw, estimate, lost);
        self.last_cycle = Some(cycle);
        self.last_freeze = Some(row.t);
        let out = match self.writer.write_cycle(row) {
            Ok(()) => {
                self.counts.cycles += 1;
                Recorded::Row(row)
            }
            Err(e) => {
                self.refuse_cycle(e.to_string());
                Recorded::Refused
            }
        };
        self.write_analog(raw, estimate, &row);
        self.note_lost_rows();
        out
    }

    /// Moves rows the writer accepted but then failed to hand to the OS from written to
    /// refused: the counts say what is in the files.
    fn note_lost_rows(&mut self) {
        let (cycles, edges) = self.writer.lost_rows();
        let analog = self.analog.as_ref().map_or(0, AnalogWriter::lost_rows);
        let (new_cycles, new_edges) = (cycles - self.lost_seen.0, edges - self.lost_seen.1);
        self.counts.refused_analog += analog - self.lost_seen.2;
        self.lost_seen = (cycles, edges, analog);
        self.counts.cycles -= new_cycles;
        self.counts.refused_cycles += new_cycles;
        self.counts.edges -= new_edges;
        self.counts.refused_edges += new_edges;
    }

    /// Writes the edges held in the window and hands every complete row to the OS now (a
    /// failure is counted at the next row). A transition of the last snapshot handed over late
    /// by the next one is then refused: this is for closing, not for the flush interval.
    pub fn flush(&mut self) {
        self.write_edges_until(None);
        self.flush_files();
    }

    /// Hands every complete row written so far to the OS (the window keeps its rows).
    fn flush_files(&mut self) {
        self.last_flush = Instant::now();
        self.flushed_t = self.last_t;
        self.flushes += 1;
        let result = self.writer.flush().and_then(|()| match &mut self.analog {
            Some(a) => a.flush(),
            None => Ok(()),
        });
        if let Err(e) = result {
            self.counts.first_refusal.get_or_insert(e.to_string());
        }
        self.note_lost_rows();
    }

    /// Writes the held edges, flushes, syncs and closes the files; returns the counts.
    pub fn finish(mut self) -> Result<RecorderCounts, RecordingError> {
        self.write_edges_until(None);
        self.note_lost_rows();
        self.writer.sync()?;
        if let Some(a) = self.analog.take() {
            a.finish()?;
        }
        Ok(std::mem::take(&mut self.counts))
    }

    /// Removes the recording (a run that failed to start).
    pub fn discard(mut self) -> Result<(), RecordingError> {
        self.window = EdgeWindow::new();
        let dir = self.writer.dir().to_path_buf();
        drop(self);
        std::fs::remove_dir_all(&dir).map_err(|source| RecordingError::Io {
            path: dir,
            action: "remove",
            source,
        })
    }

    fn count_cycle_gap(&mut self, cycle: u64) {
        let expected = self.last_cycle.map_or(0, |c| c + 1);
        if cycle > expected {
            self.counts.cycle_gaps += 1;
            self.counts.lost_cycles += cycle - expected;
        }
    }

    /// Puts the snapshot's new transitions into the window; whether channel 1 lost some, and
    /// how many.
    fn hold_edges(&mut self, raw: &RawSnapshot) -> (bool, Option<u64>) {
        let decoded = match self.decoder.decode(raw) {
            Ok(d) => d,
            Err(_) => {
                self.counts.undecodable += 1;
                self.decoder.restart();
                return (true, None);
            }
        };
        for e in decoded.edges() {
            let Some(ch) = self.recording_channel(usize::from(e.ch) - 1) else {
                continue;
            };
            let row = EdgeRow { t: self.time.map(e.t), ch, ..*e };
            if let Some(oldest) = self.window.push(row) {
                self.write_edge(oldest);
            }
        }
        let est = self.options.estimate.min(RAW_CHANNELS - 1);
        if decoded.lost[est] {
            self.counts.lost_transition_cycles += 1;
        }
        (decoded.lost[est], decoded.lost_transitions[est])
    }

    /// Writes the held edges up to `t` (all for `None`), oldest first.
    fn write_edges_until(&mut self, t: Option<u64>) {
        while let Some(row) = self.window.pop_until(t) {
            self.write_edge(row);
        }
    }

    /// Writes one edge row (a refused one is counted).
    fn write_edge(&mut self, row: EdgeRow) {
        let i = usize::from(row.ch) - 1;
        // A count that moved further than stored transitions can (a glitch, a counter that
        // restarted, a refused row before it) means transitions were not stored: the row says so.
        let jumped = match (self.last_count[i], self.max_step[i]) {
            (Some(last), Some(max)) => last.abs_diff(row.count) > max,
            _ => false,
        };
        let row = EdgeRow { gap: row.gap || jumped || self.refused_before[i], ..row };
        match self.writer.write_edge(row) {
            Ok(()) => {
                self.counts.edges += 1;
                self.last_count[i] = Some(row.count);
                self.refused_before[i] = false;
                if row.gap {
                    self.counts.edge_gaps[i] += 1;
                }
            }
            Err(err) => {
                self.counts.refused_edges += 1;
                self.refused_before[i] = true;
                self.counts.first_refusal.get_or_insert(err.to_string());
            }
        }
    }

    /// The recording's channel (1 or 2) for device channel `i`, if it is recorded.
    fn recording_channel(&self, i: usize) -> Option<u8> {
        if i == self.options.estimate {
            Some(1)
        } else if Some(i) == self.options.reference {
            Some(2)
        } else {
            None
        }
    }

    fn cycle_row(
        &self,
        cycle: u64,
        raw: &RawSnapshot,
        e: Option<&EstimateSample>,
        (lost, lost_transitions): (bool, Option<u64>),
    ) -> Cycle {
        let est = self.options.estimate.min(RAW_CHANNELS - 1);
        let mut flags = e.map_or(raw.flags, |e| e.flags);
        if lost {
            flags |= FLAG_LOST_STAMPS;
        }
        Cycle {
            cycle,
            t: self.time.map(raw.freeze_ticks),
            ch1: raw.channels[est].count,
            ch2: self.options.reference.map(|r| raw.channels[r.min(RAW_CHANNELS - 1)].count),
            u: Some(raw.dac_volts),
            x_est: e.map(|e| e.position),
            v_est: e.map(|e| e.velocity),
            a_est: e.map(|e| e.acceleration),
            flags: Some(flags),
            lost: lost_transitions,
        }
    }

    /// `analog.csv`, from the first cycle whose estimate says the daemon's analog input is
    /// enabled (the raw snapshot carries the ADC codes but not whether they mean anything).
    fn write_analog(&mut self, raw: &RawSnapshot, e: Option<&EstimateSample>, row: &Cycle) {
        if self.analog.is_none() && e.is_some_and(|e| e.analog_enabled != 0) {
            match AnalogWriter::create(self.writer.dir()) {
                Ok(a) => self.analog = Some(a),
                Err(err) => {
                    self.counts.refused_analog += 1;
                    self.counts.first_refusal.get_or_insert(err.to_string());
                    return;
                }
            }
        }
        let Some(a) = self.analog.as_mut() else {
            return;
        };
        let sample = AnalogSample {
            cycle: row.cycle,
            t: row.t,
            adc_a: raw.adc_raw[0],
            adc_b: raw.adc_raw[1],
        };
        if let Err(err) = a.write(&sample) {
            self.counts.refused_analog += 1;
            self.counts.first_refusal.get_or_insert(err.to_string());
        }
    }

    fn refuse_cycle(&mut self, why: String) {
        self.counts.refused_cycles += 1;
        self.counts.first_refusal.get_or_insert(why);
    }
}

impl Drop for SnapshotRecorder {
    /// A recorder dropped without `finish` still writes its held edges (the writer keeps its
    /// complete rows when dropped).
    fn drop(&mut self) {
        self.write_edges_until(None);
    }
}
