//! The simulator's truth, beside a recording (never inside): `REC.truth.csv` and
//! `REC.truth-edges.csv`.

use std::borrow::Borrow;
use std::path::Path;

use crate::csv_table::{CsvFile, DroppedRow, ReadMode, Row};
use crate::files::truth_paths;
use crate::line_file::LineFile;
use crate::order::{CycleOrder, TimeOrder};
use crate::RecordingError;

/// One row of `REC.truth.csv`: the true angles at a cycle's freeze.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthCycle {
    /// Cycle number, as in `cycles.csv`.
    pub cycle: u64,
    /// Freeze time, device clock ticks.
    pub t: u64,
    /// True angle in channel 1's counts.
    pub x_true: f64,
    /// True angle in channel 2's counts, if there is a channel 2.
    pub x2_true: Option<f64>,
}

/// One row of `REC.truth-edges.csv`: the true angle at a stored transition.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthEdge {
    /// Time stamp, device clock ticks, as in `edges.csv`.
    pub t: u64,
    /// Channel, 1 or 2.
    pub ch: u8,
    /// Count after the transition.
    pub count: i64,
    /// True angle at the transition, in that channel's counts.
    pub x_true: f64,
}

/// Both truth files in memory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Truth {
    /// `REC.truth.csv`, in file order.
    pub cycles: Vec<TruthCycle>,
    /// `REC.truth-edges.csv`, in file (time) order.
    pub edges: Vec<TruthEdge>,
}

/// Writes the truth files beside recording directory `rec_dir` (see [`truth_paths`]), with the
/// same whole-line buffering as the recording writer. Refuses to overwrite, a `cycle` that
/// does not increase, a decreasing `t`, and a channel other than 1 or 2.
#[derive(Debug)]
pub struct TruthWriter {
    cycles: LineFile,
    edges: LineFile,
    cycle_order: CycleOrder,
    edge_order: TimeOrder,
}

impl TruthWriter {
    /// Creates `REC.truth.csv` and `REC.truth-edges.csv` next to `rec_dir` (creating the parent
    /// directory if needed, but not `rec_dir` itself) and writes their headers.
    pub fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        let paths = truth_paths(rec_dir);
        if let Some(parent) = paths.cycles.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| RecordingError::io(parent, "create", e))?;
        }
        let cycles = LineFile::create(paths.cycles, &["cycle", "t", "x_true", "x2_true"])?;
        // The second file refused (it exists, say): the first is removed, nothing is left.
        let edges = match LineFile::create(paths.edges, &["t", "ch", "count", "x_true"]) {
            Ok(f) => f,
            Err(e) => {
                let first = cycles.path().to_path_buf();
                drop(cycles);
                let _ = std::fs::remove_file(first);
                return Err(e);
            }
        };
        Ok(Self {
            cycles,
            edges,
            cycle_order: CycleOrder::default(),
            edge_order: TimeOrder::default(),
        })
    }

    /// Removes both truth files (a start that failed after they were created).
    pub fn discard(self) -> Result<(), RecordingError> {
        let paths = [self.cycles.path().to_path_buf(), self.edges.path().to_path_buf()];
        drop(self);
        for p in paths {
            std::fs::remove_file(&p).map_err(|e| RecordingError::io(&p, "remove", e))?;
        }
        Ok(())
    }

    /// Appends one row to `REC.truth.csv` (accepts `TruthCycle` or `&TruthCycle`).
    pub fn write_cycle(&mut self, cycle: impl Borrow<TruthCycle>) -> Result<(), RecordingError> {
        let c = cycle.borrow();
        let line = self.cycles.next_line();
        self.cycle_order.accept(c.cycle, c.t, self.cycles.path(), line)?;
        self.cycles.u64(c.cycle);
        self.cycles.u64(c.t);
        self.cycles.f64(c.x_true);
        self.cycles.opt_f64(c.x2_true);
        self.cycles.end_row()
    }

    /// Appends one row to `REC.truth-edges.csv` (accepts `TruthEdge` or `&TruthEdge`).
    pub fn write_edge(&mut self, edge: impl Borrow<TruthEdge>) -> Result<(), RecordingError> {
        let e = edge.borrow();
        let line = self.edges.next_line();
        check_channel(e.ch, self.edges.path(), line)?;
        self.edge_order.accept(e.t, self.edges.path(), line)?;
        self.edges.u64(e.t);
        self.edges.u64(u64::from(e.ch));
        self.edges.i64(e.count);
        self.edges.f64(e.x_true);
        self.edges.end_row()
    }

    /// Hands all rows written so far to the OS.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.cycles.flush()?;
        self.edges.flush()
    }

    /// Rows that were accepted and then lost because handing them to the OS failed (a row
    /// refused with an error is not among them).
    pub fn lost_rows(&self) -> u64 {
        self.cycles.lost_rows() + self.edges.lost_rows()
    }

    /// Flushes, syncs and closes both files.
    pub fn finish(mut self) -> Result<(), RecordingError> {
        self.cycles.sync()?;
        self.edges.sync()
    }
}

impl Truth {
    /// Reads the truth beside recording directory `rec_dir`, strictly.
    pub fn read(rec_dir: &Path) -> Result<Truth, RecordingError> {
        Self::read_with(rec_dir, ReadMode::Strict).map(|(t, _)| t)
    }

    /// Reads like [`Truth::read`] but drops a truncated final row, returning it as a warning.
    pub fn read_lenient(rec_dir: &Path) -> Result<(Truth, Vec<DroppedRow>), RecordingError> {
        Self::read_with(rec_dir, ReadMode::Lenient)
    }

    /// Reads with the given [`ReadMode`]; the warnings are empty in strict mode.
    pub fn read_with(
        rec_dir: &Path,
        mode: ReadMode,
    ) -> Result<(Truth, Vec<DroppedRow>), RecordingError> {
        let paths = truth_paths(rec_dir);
        let mut warnings = Vec::new();
        let file = CsvFile::load(paths.cycles)?;
        warnings.extend(file.tail(mode)?);
        let cycles = read_cycles(&file)?;
        let file = CsvFile::load(paths.edges)?;
        warnings.extend(file.tail(mode)?);
        let edges = read_edges(&file)?;
        Ok((Truth { cycles, edges }, warnings))
    }

    /// The truth edges of channel `ch`, in time order.
    pub fn edges_of(&self, ch: u8) -> impl Iterator<Item = &TruthEdge> + '_ {
        self.edges.iter().filter(move |e| e.ch == ch)
    }
}

fn read_cycles(file: &CsvFile) -> Result<Vec<TruthCycle>, RecordingError> {
    let rows = file.rows()?;
    let [c_cycle, c_t, c_x] = rows.required_all(["cycle", "t", "x_true"])?;
    let c_x2 = rows.optional("x2_true")?;
    let parse = |row: &Row<'_>| {
        Ok(TruthCycle {
            cycle: row.u64(c_cycle, "cycle")?,
            t: row.u64(c_t, "t")?,
            x_true: row.f64(c_x, "x_true")?,
            x2_true: row.opt(c_x2, "x2_true", Row::f64)?,
        })
    };
    // Gaps are the recording's business; here only the order matters.
    rows.in_cycle_order(file.line_count(), parse, |c| (c.cycle, c.t))
}

fn read_edges(file: &CsvFile) -> Result<Vec<TruthEdge>, RecordingError> {
    let mut rows = file.rows()?;
    let [c_t, c_ch, c_count, c_x] = rows.required_all(["t", "ch", "count", "x_true"])?;
    let mut out = Vec::with_capacity(file.line_count());
    let mut order = TimeOrder::default();
    while let Some(row) = rows.next_row()? {
        let e = TruthEdge {
            t: row.u64(c_t, "t")?,
            ch: row.channel(c_ch, "ch")?,
            count: row.i64(c_count, "count")?,
            x_true: row.f64(c_x, "x_true")?,
        };
        check_channel(e.ch, &file.path, row.line)?;
        order.accept(e.t, &file.path, row.line)?;
        out.push(e);
    }
    Ok(out)
}

fn check_channel(ch: u8, path: &Path, line: u64) -> Result<(), RecordingError> {
    if matches!(ch, 1 | 2) {
        Ok(())
    } else {
        Err(RecordingError::UnknownChannel {
            path: path.to_path_buf(),
            line,
            column: "ch",
            ch: u64::from(ch),
        })
    }
}
