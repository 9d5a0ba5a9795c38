//! The optional analog channel: `REC/analog.csv` (the two ADC codes of each freeze, part of the
//! measurement) and the simulator's `REC.truth-analog.csv` beside the recording (the true line
//! phase at each sample).

use std::ffi::OsString;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use crate::csv_table::{CsvFile, ReadMode, Row};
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

/// A cell after `cycle` and `t`: an ADC code or a float.
enum Cell {
    Code(u16),
    Float(f64),
}

/// Writes one analog file in whole lines, without allocating per row: `R` is its row,
/// [`AnalogSample`] or [`AnalogTruthSample`]. Refuses to overwrite, and refuses (writing
/// nothing) a `cycle` that does not increase or a decreasing `t`; floats round-trip exactly.
#[derive(Debug)]
pub struct AnalogRowWriter<R> {
    file: LineFile,
    order: CycleOrder,
    row: PhantomData<fn(&R)>,
}

/// Writes `REC/analog.csv`.
pub type AnalogWriter = AnalogRowWriter<AnalogSample>;

/// Writes `REC.truth-analog.csv` beside recording directory `rec_dir`, as [`AnalogWriter`]
/// does `analog.csv`.
pub type AnalogTruthWriter = AnalogRowWriter<AnalogTruthSample>;

impl<R> AnalogRowWriter<R> {
    fn new(file: LineFile) -> Self {
        Self { file, order: CycleOrder::default(), row: PhantomData }
    }

    /// Appends the row of `cycle` and `t` with the cells `rest`.
    fn put(&mut self, cycle: u64, t: u64, rest: [Cell; 2]) -> Result<(), RecordingError> {
        let line = self.file.next_line();
        self.order.accept(cycle, t, self.file.path(), line)?;
        self.file.u64(cycle);
        self.file.u64(t);
        for cell in rest {
            match cell {
                Cell::Code(v) => self.file.u64(u64::from(v)),
                Cell::Float(v) => self.file.f64(v),
            }
        }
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

impl AnalogWriter {
    /// Creates `analog.csv` in the existing recording directory `rec_dir` and writes its header.
    pub fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        Ok(Self::new(LineFile::create(rec_dir.join(ANALOG_FILE), &ANALOG_HEADER)?))
    }

    /// Appends one row.
    pub fn write(&mut self, s: &AnalogSample) -> Result<(), RecordingError> {
        self.put(s.cycle, s.t, [Cell::Code(s.adc_a), Cell::Code(s.adc_b)])
    }
}

impl AnalogTruthWriter {
    /// Creates `REC.truth-analog.csv` next to `rec_dir` (creating the parent directory if
    /// needed) and writes its header.
    pub fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        let path = truth_analog_path(rec_dir);
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| RecordingError::io(parent, "create", e))?;
        }
        Ok(Self::new(LineFile::create(path, &TRUTH_HEADER)?))
    }

    /// Appends one row.
    pub fn write(&mut self, s: &AnalogTruthSample) -> Result<(), RecordingError> {
        self.put(s.cycle, s.t, [Cell::Float(s.line_true), Cell::Float(s.tau_true)])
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
    let rows = file.rows()?;
    let [c_cycle, c_t, c_a, c_b] = rows.required_all(ANALOG_HEADER)?;
    let parse = |row: &Row<'_>| {
        Ok(AnalogSample {
            cycle: row.u64(c_cycle, "cycle")?,
            t: row.u64(c_t, "t")?,
            adc_a: row.u16(c_a, "adc_a")?,
            adc_b: row.u16(c_b, "adc_b")?,
        })
    };
    let out = rows.in_cycle_order(file.line_count(), parse, |s| (s.cycle, s.t))?;
    file.tail(ReadMode::Strict)?;
    Ok(Some(out))
}

/// Reads `REC.truth-analog.csv` beside `rec_dir` strictly, as [`read_analog`] does; `None` when
/// there is no such file. `tau_true` is optional (it is derived from `line_true`).
pub fn read_analog_truth(rec_dir: &Path) -> Result<Option<Vec<AnalogTruthSample>>, RecordingError> {
    let Some(file) = load_if_present(truth_analog_path(rec_dir))? else {
        return Ok(None);
    };
    let rows = file.rows()?;
    let [c_cycle, c_t, c_line] = rows.required_all(["cycle", "t", "line_true"])?;
    let c_tau = rows.optional("tau_true")?;
    let parse = |row: &Row<'_>| {
        let line_true = row.f64(c_line, "line_true")?;
        let mut s =
            AnalogTruthSample::new(row.u64(c_cycle, "cycle")?, row.u64(c_t, "t")?, line_true);
        if let Some(tau) = row.opt(c_tau, "tau_true", Row::f64)? {
            s.tau_true = tau;
        }
        Ok(s)
    };
    let out = rows.in_cycle_order(file.line_count(), parse, |s| (s.cycle, s.t))?;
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
