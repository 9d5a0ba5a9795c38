//! File output: a `stampd-recording/1` of the whole run, written by the housekeeping thread
//! (never the loop) with the one recorder `stampctl log` uses too ([`SnapshotRecorder`]).

use std::path::Path;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;

use recorder::{Recorded, RecorderCounts, RecorderOptions, SnapshotRecorder, FLUSH_EVERY};
use recording::{
    Channel1Meta, Channel2Meta, Meta, RecordingError, SourceKind, TruthCycle, TruthWriter,
};

use crate::config::Config;
use crate::events::CycleRecord;
use shm_schema::Stats;

/// The recorder's figures as the loop's statistics publish them (`Stats::record_*`): written
/// by the housekeeping thread after each cycle it records, read by the loop when it publishes
/// statistics. Plain atomics, so the loop never waits for the writer.
#[derive(Debug, Default)]
pub struct RecordStatus {
    state: AtomicU32,
    cycles: AtomicU64,
    lost_cycles: AtomicU64,
    lost_transition_cycles: AtomicU64,
    refused_rows: AtomicU64,
    /// Cycle records the loop could not queue for the recorder (the housekeeping queue was
    /// full): written by the loop only.
    unqueued: AtomicU64,
}

impl RecordStatus {
    /// Copies the figures into `stats`.
    pub fn fill(&self, stats: &mut Stats) {
        stats.record_state = self.state.load(Ordering::Relaxed);
        stats.record_cycles = self.cycles.load(Ordering::Relaxed);
        stats.record_lost_cycles = self.lost_cycles.load(Ordering::Relaxed);
        stats.record_lost_transition_cycles = self.lost_transition_cycles.load(Ordering::Relaxed);
        // The recorder's refusals, and every cycle it was never given (counted by the loop
        // now, by the recorder when it next writes).
        stats.record_refused_rows =
            self.refused_rows.load(Ordering::Relaxed) + self.unqueued.load(Ordering::Relaxed);
    }

    /// The loop could not queue a cycle for the recorder: that cycle's rows are never written.
    pub fn note_unqueued(&self) {
        // One writer (the loop): a load and a store, no read-modify-write needed.
        let n = self.unqueued.load(Ordering::Relaxed);
        self.unqueued.store(n + 1, Ordering::Relaxed);
    }

    /// Cycles the loop could not queue so far.
    pub fn unqueued(&self) -> u64 {
        self.unqueued.load(Ordering::Relaxed)
    }

    /// Marks the recording as stopped after an error (the figures stay those at the stop).
    pub fn stopped(&self) {
        self.state.store(shm_schema::RECORD_STOPPED, Ordering::Relaxed);
    }

    /// Stores the recorder's figures; `unqueued_seen` of its refused rows are cycles the loop
    /// could not queue, which [`RecordStatus::fill`] adds from the loop's own count.
    fn update(&self, counts: &RecorderCounts, truth_refused: u64, unqueued_seen: u64) {
        self.cycles.store(counts.cycles, Ordering::Relaxed);
        self.lost_cycles.store(counts.lost_cycles, Ordering::Relaxed);
        self.lost_transition_cycles.store(counts.lost_transition_cycles, Ordering::Relaxed);
        self.refused_rows
            .store(counts.refused() + truth_refused - unqueued_seen, Ordering::Relaxed);
    }
}

/// Writes every cycle of the run as a recording (both channels' transitions, losses marked),
/// and on simulated backends the truth of each freeze beside it. A cycle without a device has
/// no row: the recording shows it as a gap in `cycle`.
#[derive(Debug)]
pub struct Recorder {
    rows: SnapshotRecorder,
    truth: Option<TruthWriter>,
    has_reference: bool,
    estimate: usize,
    reference: usize,
    truth_refused: u64,
    /// The rows' flushes when the truth was last handed to the OS: it follows every flush of
    /// the rows, so a `kill -9` loses no more of it than of the recording.
    truth_flushed: u64,
    status: Arc<RecordStatus>,
    /// Cycles the loop could not queue, as far as the counts already hold them.
    unqueued_seen: u64,
}

impl Recorder {
    /// Creates the recording `dir` (which must not exist) for a daemon running `config`; with
    /// `simulated` the truth files beside it too. On failure nothing it created is left.
    pub fn create(dir: &Path, config: &Config, simulated: bool) -> Result<Self, RecordingError> {
        let ch = &config.channels;
        let skip = match ch.mode {
            crate::config::StorageMode::Skip => u32::from(ch.skip_delay),
            _ => 0,
        };
        let (estimate_cpr, reference_cpr) = match ch.estimate {
            2 => (ch.ch2_counts_per_rev, ch.ch1_counts_per_rev),
            _ => (ch.ch1_counts_per_rev, ch.ch2_counts_per_rev),
        };
        let ch1 = Channel1Meta { counts_per_rev: estimate_cpr, skip };
        let mut meta =
            Meta::new(config.estimator.clock_hz, config.servo.rate_hz, ch1, SourceKind::Stampd);
        let has_reference = ch.reference > 0;
        if has_reference {
            // A fast reference outruns the five registers: only some of its transitions are
            // kept (each loss is still marked).
            meta.ch2 = Some(Channel2Meta { counts_per_rev: reference_cpr, all_edges: false });
        }
        meta.source.extra.insert("writer".into(), "stampd [record]".into());
        // Validated with the configuration; the rows stay in counts, the scale goes beside them.
        if let Ok(units) = config.units.to_units() {
            recorder::note_units(&mut meta.source, &units);
        }
        let estimate = usize::from(ch.estimate.max(1) - 1);
        let reference = usize::from(ch.reference.max(1) - 1);
        let options = RecorderOptions {
            estimate,
            reference: has_reference.then_some(reference),
            cycle_origin: Some(0),
            flush_every: FLUSH_EVERY,
        };
        let rows = SnapshotRecorder::create(dir, &meta, options)?;
        let truth = if simulated {
            match TruthWriter::create(dir) {
                Ok(t) => Some(t),
                Err(e) => {
                    let _ = rows.discard();
                    return Err(e);
                }
            }
        } else {
            None
        };
        Ok(Recorder {
            rows,
            truth,
            has_reference,
            estimate,
            reference,
            truth_refused: 0,
            truth_flushed: 0,
            status: Arc::new(RecordStatus {
                state: AtomicU32::new(shm_schema::RECORD_ACTIVE),
                ..RecordStatus::default()
            }),
            unqueued_seen: 0,
        })
    }

    /// The figures the loop's statistics publish (shared; updated after every cycle written).
    pub fn status(&self) -> Arc<RecordStatus> {
        Arc::clone(&self.status)
    }

    /// Writes one cycle. Rows that cannot be written are counted, not fatal.
    pub fn write(&mut self, r: &CycleRecord) -> Result<(), RecordingError> {
        self.note_unqueued();
        self.write_rows(r);
        self.flush_truth_if_due();
        self.update_status();
        Ok(())
    }

    /// Counts the cycles the loop could not queue since the last look as rows not written.
    fn note_unqueued(&mut self) {
        let unqueued = self.status.unqueued();
        if unqueued > self.unqueued_seen {
            self.rows.not_received(
                unqueued - self.unqueued_seen,
                "the loop's event queue was full: cycles never reached the recorder",
            );
            self.unqueued_seen = unqueued;
        }
    }

    fn update_status(&self) {
        self.status.update(self.rows.counts(), self.truth_lost(), self.unqueued_seen);
    }

    fn write_rows(&mut self, r: &CycleRecord) {
        let Some(raw) = &r.raw else {
            self.rows.device_error();
            return;
        };
        let Recorded::Row(row) = self.rows.record(raw, Some(&r.sample)) else {
            return;
        };
        if let (Some(truth), Some(x)) = (self.truth.as_mut(), r.truth) {
            let written = truth.write_cycle(TruthCycle {
                cycle: row.cycle,
                t: row.t,
                x_true: x[self.estimate],
                x2_true: self.has_reference.then_some(x[self.reference]),
            });
            if written.is_err() {
                self.truth_refused += 1;
            }
        }
    }

    fn flush_truth_if_due(&mut self) {
        if self.rows.flushes() != self.truth_flushed {
            self.flush_truth();
        }
    }

    fn flush_truth(&mut self) {
        self.truth_flushed = self.rows.flushes();
        if let Some(truth) = self.truth.as_mut() {
            // A failure loses the rows it held: the truth writer counts them.
            let _ = truth.flush();
        }
    }

    /// Truth rows refused, or accepted and then lost in a failed write.
    fn truth_lost(&self) -> u64 {
        self.truth_refused + self.truth.as_ref().map_or(0, TruthWriter::lost_rows)
    }

    /// Hands every complete row, and the truth, to the OS now (what the flush interval does).
    pub fn flush(&mut self) {
        self.rows.flush();
        self.flush_truth();
        self.update_status();
    }

    /// What was written so far.
    pub fn counts(&self) -> &RecorderCounts {
        self.rows.counts()
    }

    /// Rows that could not be written so far (recording and truth).
    pub fn rows_refused(&self) -> u64 {
        let unqueued = self.status.unqueued() - self.unqueued_seen;
        self.rows.counts().refused() + self.truth_lost() + unqueued
    }

    /// Removes the recording and its truth (a start that failed).
    pub fn discard(self) -> Result<(), RecordingError> {
        if let Some(t) = self.truth {
            t.discard()?;
        }
        self.rows.discard()
    }

    /// Flushes, syncs and closes everything; returns the counts (with every cycle the loop
    /// could not queue, when the loop has ended).
    pub fn finish(mut self) -> Result<RecorderCounts, RecordingError> {
        self.note_unqueued();
        self.update_status();
        let counts = self.rows.finish()?;
        if let Some(truth) = self.truth {
            truth.finish()?;
        }
        Ok(counts)
    }
}
