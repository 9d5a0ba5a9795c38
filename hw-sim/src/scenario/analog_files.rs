//! The analog channel's files of a recording, through the `recording` crate's writers:
//! `REC/analog.csv` (the ADC samples, part of the measurement) and `REC.truth-analog.csv`
//! beside it (the true line phase at each sample).

use std::path::Path;

use recording::{AnalogSample, AnalogTruthSample, AnalogTruthWriter, AnalogWriter, RecordingError};

/// One freeze's ADC samples and their truth.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AnalogRow {
    pub(crate) cycle: u64,
    pub(crate) t: u64,
    pub(crate) adc: [u16; 2],
    pub(crate) line_true: f64,
}

/// Both files, open for writing.
pub(crate) struct AnalogFiles {
    samples: AnalogWriter,
    truth: AnalogTruthWriter,
}

impl AnalogFiles {
    /// Creates both files (refusing to overwrite) and writes their headers.
    pub(crate) fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        Ok(Self {
            samples: AnalogWriter::create(rec_dir)?,
            truth: AnalogTruthWriter::create(rec_dir)?,
        })
    }

    /// Appends one row to each file.
    pub(crate) fn write(&mut self, r: &AnalogRow) -> Result<(), RecordingError> {
        self.samples.write(&AnalogSample {
            cycle: r.cycle,
            t: r.t,
            adc_a: r.adc[0],
            adc_b: r.adc[1],
        })?;
        self.truth.write(&AnalogTruthSample::new(r.cycle, r.t, r.line_true))
    }

    /// Removes the truth file (`analog.csv` goes with the recording directory).
    pub(crate) fn discard(self) -> Result<(), RecordingError> {
        drop(self.samples);
        self.truth.discard()
    }

    /// Flushes and syncs both files.
    pub(crate) fn finish(self) -> Result<(), RecordingError> {
        self.samples.finish()?;
        self.truth.finish()
    }
}
