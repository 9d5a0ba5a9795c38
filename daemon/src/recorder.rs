//! File output: a `stampd-recording/1` of every cycle, written by the housekeeping thread.

use std::path::Path;

use recording::{
    AnalogSample, AnalogWriter, Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta,
    RecordingError, RecordingWriter, SourceKind, TruthCycle, TruthWriter,
};

use crate::config::Config;
use crate::events::CycleRecord;
use crate::samples::{FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED};

/// Writes cycles and stored transitions of the estimated channel as a recording, and the
/// simulator's truth beside it when there is one. With `[analog]` the ADC samples of every
/// cycle go to `analog.csv` in the recording (`recording/FORMAT.md`).
#[derive(Debug)]
pub struct Recorder {
    writer: RecordingWriter,
    truth: Option<TruthWriter>,
    analog: Option<AnalogWriter>,
    has_reference: bool,
    estimate: usize,
    reference: usize,
    rows_refused: u64,
    last_edge_t: Option<u64>,
}

impl Recorder {
    /// Creates the recording `dir` for a daemon running `config`.
    pub fn create(dir: &Path, config: &Config, simulated: bool) -> Result<Self, RecordingError> {
        let ch = &config.channels;
        let skip = match ch.mode {
            crate::config::StorageMode::Skip => u32::from(ch.skip_delay),
            _ => 0,
        };
        let ch1 = Channel1Meta {
            counts_per_rev: ch.ch1_counts_per_rev,
            skip,
        };
        let mut meta = Meta::new(
            config.estimator.clock_hz,
            config.servo.rate_hz,
            ch1,
            SourceKind::Stampd,
        );
        let has_reference = ch.reference > 0;
        if has_reference {
            meta.ch2 = Some(Channel2Meta {
                counts_per_rev: ch.ch2_counts_per_rev,
                all_edges: true,
            });
        }
        let columns = CycleColumns {
            ch2: has_reference,
            u: true,
            estimates: true,
            flags: true,
            lost: false,
        };
        let writer = RecordingWriter::create(dir, &meta, columns)?;
        let truth = if simulated {
            Some(TruthWriter::create(dir)?)
        } else {
            None
        };
        let analog = if config.analog.enabled {
            Some(AnalogWriter::create(dir)?)
        } else {
            None
        };
        Ok(Recorder {
            writer,
            truth,
            analog,
            has_reference,
            estimate: usize::from(ch.estimate - 1),
            reference: usize::from(ch.reference.max(1) - 1),
            rows_refused: 0,
            last_edge_t: None,
        })
    }

    /// Writes one cycle; a cycle without a device is left out (a gap in `cycle`). Rows the
    /// writer refuses (lost stamps make count jumps) are counted, not fatal.
    pub fn write(&mut self, r: &CycleRecord) -> Result<(), RecordingError> {
        let s = &r.sample;
        if s.flags & FLAG_DEVICE_ERROR != 0 {
            return Ok(());
        }
        if s.flags & FLAG_DEVICE_RECONNECTED != 0 {
            // The count history restarts: edges from before are not comparable.
            self.last_edge_t = None;
        }
        for tr in &r.transitions[..usize::from(r.new_transitions)] {
            if self.last_edge_t.is_some_and(|t| tr.t < t) {
                continue;
            }
            let edge = EdgeRow {
                t: tr.t,
                ch: 1,
                count: tr.count,
                gap: false,
            };
            match self.writer.write_edge(edge) {
                Ok(()) => self.last_edge_t = Some(tr.t),
                Err(_) => self.rows_refused += 1,
            }
        }
        let cycle = Cycle {
            cycle: s.cycle,
            t: s.freeze_ticks,
            ch1: s.count,
            ch2: self.has_reference.then_some(s.reference_count),
            u: Some(s.command_volts),
            x_est: Some(s.position),
            v_est: Some(s.velocity),
            a_est: Some(s.acceleration),
            flags: Some(s.flags),
            lost: None,
        };
        if self.writer.write_cycle(cycle).is_err() {
            self.rows_refused += 1;
            return Ok(());
        }
        if let (Some(analog), Some(adc)) = (self.analog.as_mut(), r.adc) {
            analog.write(&AnalogSample {
                cycle: s.cycle,
                t: s.freeze_ticks,
                adc_a: adc[0],
                adc_b: adc[1],
            })?;
        }
        if let (Some(truth), Some(x)) = (self.truth.as_mut(), r.truth) {
            truth.write_cycle(TruthCycle {
                cycle: s.cycle,
                t: s.freeze_ticks,
                x_true: x[self.estimate],
                x2_true: self.has_reference.then_some(x[self.reference]),
            })?;
        }
        Ok(())
    }

    /// Rows the writer refused.
    pub fn rows_refused(&self) -> u64 {
        self.rows_refused
    }

    /// Flushes and syncs everything.
    pub fn finish(self) -> Result<(), RecordingError> {
        self.writer.finish()?;
        if let Some(truth) = self.truth {
            truth.finish()?;
        }
        if let Some(analog) = self.analog {
            analog.finish()?;
        }
        Ok(())
    }
}
