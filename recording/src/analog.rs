//! The optional analog channel: `REC/analog.csv` (the two ADC codes of each freeze, part of the
//! measurement) and the simulator's `REC.truth-analog.csv` beside the recording (the true line
//! phase at each sample).

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use crate::csv_table::{CsvFile, ReadMode};
use crate::files::truth_paths;
use crate::line_file::LineFile;
use crate::order::CycleOrder;
use crate::RecordingError;

/// `analog.csv`: the ADC samples, inside the recording directory.
pub const ANALOG_FILE: &str = "analog.csv";

/// One row of `analog.csv`: the two ADC inputs, sampled simultaneously at a cycle's freeze.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AnalogSample {
    /// Cycle number, as in `cycles.csv`.
    pub cycle: u64,
    /// Freeze time, device clock ticks.
    pub t: u64,
    /// Raw 12-bit code of ADC input 1 (signal a, `a ∝ sin 2π·line`).
    pub adc_a: u16,
    /// Raw 12-bit code of ADC input 2 (signal b).
    pub adc_b: u16,
}

/// One row of `REC.truth-analog.csv`: the true line phase at an analog sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AnalogTruthSample {
    /// Cycle number, as in `analog.csv`.
    pub cycle: u64,
    /// Freeze time, device clock ticks.
    pub t: u64,
    /// True line phase, lines, unwrapped.
    pub line_true: f64,
    /// Its fractional part, in [0, 1).
    pub tau_true: f64,
}

impl AnalogTruthSample {
    /// The row for `line_true`, with `tau_true` its fractional part.
    pub fn new(cycle: u64, t: u64, line_true: f64) -> Self {
        Self { cycle, t, line_true, tau_true: line_true - line_true.floor() }
    }
}

/// `REC.truth-analog.csv` for recording directory `rec_dir`: beside it, like [`truth_paths`].
pub fn truth_analog_path(rec_dir: &Path) -> PathBuf {
    let cycles = truth_paths(rec_dir).cycles.into_os_string();
    let text = cycles.to_string_lossy();
    let mut base: OsString = text.strip_suffix(".truth.csv").unwrap_or(&text).into();
    base.push(".truth-analog.csv");
    PathBuf::from(base)
}

const ANALOG_HEADER: [&str; 4] = ["cycle", "t", "adc_a", "adc_b"];
const TRUTH_HEADER: [&str; 4] = ["cycle", "t", "line_true", "tau_true"];

/// Writes `REC/analog.csv` in whole lines, without allocating per row. Refuses to overwrite, and
/// refuses (writing nothing) a `cycle` that does not increase or a decreasing `t`.
#[derive(Debug)]
pub struct AnalogWriter {
    file: LineFile,
    order: CycleOrder,
}

impl AnalogWriter {
    /// Creates `analog.csv` in the existing recording directory `rec_dir` and writes its header.
    pub fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        Ok(Self {
            file: LineFile::create(rec_dir.join(ANALOG_FILE), &ANALOG_HEADER)?,
            order: CycleOrder::default(),
        })
    }

    /// Appends one row.
    pub fn write(&mut self, s: &AnalogSample) -> Result<(), RecordingError> {
        let line = self.file.next_line();
        self.order.accept(s.cycle, s.t, self.file.path(), line)?;
        self.file.u64(s.cycle);
        self.file.u64(s.t);
        self.file.u64(u64::from(s.adc_a));
        self.file.u64(u64::from(s.adc_b));
        self.file.end_row()
    }

    /// Hands all rows written so far to the OS.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.file.flush()
    }

    /// Rows that were accepted and then lost because handing them to the OS failed (a row
    /// refused with an error is not among them).
    pub fn lost_rows(&self) -> u64 {
        self.file.lost_rows()
    }

    /// Flushes, syncs and closes the file.
    pub fn finish(mut self) -> Result<(), RecordingError> {
        self.file.sync()
    }
}

/// Writes `REC.truth-analog.csv` beside recording directory `rec_dir`, as [`AnalogWriter`] does
/// `analog.csv` (same order rules; floats round-trip exactly).
#[derive(Debug)]
pub struct AnalogTruthWriter {
    file: LineFile,
    order: CycleOrder,
}

impl AnalogTruthWriter {
    /// Creates `REC.truth-analog.csv` next to `rec_dir` (creating the parent directory if
    /// needed) and writes its header.
    pub fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        let path = truth_analog_path(rec_dir);
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| RecordingError::io(parent, "create", e))?;
        }
        Ok(Self { file: LineFile::create(path, &TRUTH_HEADER)?, order: CycleOrder::default() })
    }

    /// Appends one row.
    pub fn write(&mut self, s: &AnalogTruthSample) -> Result<(), RecordingError> {
        let line = self.file.next_line();
        self.order.accept(s.cycle, s.t, self.file.path(), line)?;
        self.file.u64(s.cycle);
        self.file.u64(s.t);
        self.file.f64(s.line_true);
        self.file.f64(s.tau_true);
        self.file.end_row()
    }

    /// Hands all rows written so far to the OS.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.file.flush()
    }

    /// Rows that were accepted and then lost because handing them to the OS failed (a row
    /// refused with an error is not among them).
    pub fn lost_rows(&self) -> u64 {
        self.file.lost_rows()
    }

    /// Flushes, syncs and closes the file.
    pub fn finish(mut self) -> Result<(), RecordingError> {
        self.file.sync()
    }

    /// Removes the file: for a recording that failed, so that no half-made truth is left.
    pub fn discard(self) -> Result<(), RecordingError> {
        let path = self.file.path().to_path_buf();
        drop(self);
        std::fs::remove_file(&path).map_err(|e| RecordingError::io(&path, "remove", e))
    }
}

/// Reads `rec_dir/analog.csv` strictly; `None` when the recording has no such file.
///
/// Checks the columns, every cell (`adc_a`, `adc_b` must be `u16` codes), `cycle` increasing,
/// `t` non-decreasing, and that the last row is complete; errors name file, line and problem.
/// What the codes mean (saturation, dead channels) is the caller's business.
pub fn read_analog(rec_dir: &Path) -> Result<Option<Vec<AnalogSample>>, RecordingError> {
    let Some(file) = load_if_present(rec_dir.join(ANALOG_FILE))? else {
        return Ok(None);
    };
    let mut rows = file.rows()?;
    let [c_cycle, c_t, c_a, c_b] = ANALOG_HEADER.map(|c| rows.required(c));
    let (c_cycle, c_t, c_a, c_b) = (c_cycle?, c_t?, c_a?, c_b?);
    let mut out = Vec::with_capacity(file.line_count());
    let mut order = CycleOrder::default();
    while let Some(row) = rows.next_row()? {
        let s = AnalogSample {
            cycle: row.u64(c_cycle, "cycle")?,
            t: row.u64(c_t, "t")?,
            adc_a: row.u16(c_a, "adc_a")?,
            adc_b: row.u16(c_b, "adc_b")?,
        };
        order.accept(s.cycle, s.t, &file.path, row.line)?;
        out.push(s);
    }
    file.tail(ReadMode::Strict)?;
    Ok(Some(out))
}

/// Reads `REC.truth-analog.csv` beside `rec_dir` strictly, as [`read_analog`] does; `None` when
/// there is no such file. `tau_true` is optional (it is derived from `line_true`).
pub fn read_analog_truth(rec_dir: &Path) -> Result<Option<Vec<AnalogTruthSample>>, RecordingError> {
    let Some(file) = load_if_present(truth_analog_path(rec_dir))? else {
        return Ok(None);
    };
    let mut rows = file.rows()?;
    let c_cycle = rows.required("cycle")?;
    let c_t = rows.required("t")?;
    let c_line = rows.required("line_true")?;
    let c_tau = rows.optional("tau_true")?;
    let mut out = Vec::with_capacity(file.line_count());
    let mut order = CycleOrder::default();
    while let Some(row) = rows.next_row()? {
        let line_true = row.f64(c_line, "line_true")?;
        let mut s =
            AnalogTruthSample::new(row.u64(c_cycle, "cycle")?, row.u64(c_t, "t")?, line_true);
        if let Some(tau) = row.opt_f64(c_tau, "tau_true")? {
            s.tau_true = tau;
        }
        order.accept(s.cycle, s.t, &file.path, row.line)?;
        out.push(s);
    }
    file.tail(ReadMode::Strict)?;
    Ok(Some(out))
}

fn load_if_present(path: PathBuf) -> Result<Option<CsvFile>, RecordingError> {
    match CsvFile::load(path) {
        Ok(f) => Ok(Some(f)),
        Err(RecordingError::MissingFile { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}
