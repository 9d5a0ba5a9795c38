//! [`RecordingWriter`]: the one writer of `stampd-recording/1`.

use std::borrow::Borrow;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::files::{CYCLES_FILE, EDGES_FILE, META_FILE};
use crate::line_file::LineFile;
use crate::order::{CycleOrder, EdgeOrder};
use crate::{Cycle, CycleColumns, EdgeRow, Meta, RecordingError};

/// Writes a recording directory: `meta.toml` first (complete and on disk before anything else),
/// then `cycles.csv` and `edges.csv` row by row.
///
/// Rows are buffered (64 KiB per file, no allocation per row) and handed to the OS only in whole
/// lines, so a killed writer leaves only complete rows. The writer refuses, with an error and
/// without writing anything, every row the reader would refuse: a `cycle` that does not
/// increase, a `t` that decreases, an edge on a channel the meta does not describe, a count jump
/// larger than `skip + 1` on a channel that stores all its transitions, or a value for a column
/// the writer was created without. Gaps in `cycle` are allowed: they record lost cycles.
///
/// Call [`RecordingWriter::finish`] at the end; dropping the writer flushes complete rows but
/// cannot report errors and does not sync.
#[derive(Debug)]
pub struct RecordingWriter {
    dir: PathBuf,
    columns: CycleColumns,
    has_ch2: bool,
    cycles: LineFile,
    edges: LineFile,
    cycle_order: CycleOrder,
    edge_order: EdgeOrder,
}

impl RecordingWriter {
    /// Creates the recording directory `dir` (and its parents) and writes `meta.toml` and the
    /// CSV headers. Refuses a `dir` that already exists (a recording is one new directory, never
    /// files scattered into an existing one) and an invalid `meta` (non-positive rates, zero
    /// counts per revolution, `kind` among the extra source keys). When it fails after creating
    /// `dir`, it removes `dir` again, so a retry is not refused.
    pub fn create(dir: &Path, meta: &Meta, columns: CycleColumns) -> Result<Self, RecordingError> {
        let meta_path = dir.join(META_FILE);
        meta.check().map_err(|(key, message)| RecordingError::BadMetaValue {
            path: meta_path.clone(),
            line: None,
            key,
            message,
        })?;
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| RecordingError::io(parent, "create", e))?;
        }
        std::fs::create_dir(dir).map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => {
                RecordingError::AlreadyExists { path: dir.to_path_buf() }
            }
            _ => RecordingError::io(dir, "create", e),
        })?;
        Self::start(dir, &meta_path, meta, columns).inspect_err(|_| {
            let _ = std::fs::remove_dir_all(dir);
        })
    }

    /// Writes `meta.toml` and the headers into the new, empty `dir`.
    fn start(
        dir: &Path,
        meta_path: &Path,
        meta: &Meta,
        columns: CycleColumns,
    ) -> Result<Self, RecordingError> {
        write_meta(dir, meta_path, meta)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            columns,
            has_ch2: meta.ch2.is_some(),
            cycles: LineFile::create(dir.join(CYCLES_FILE), &columns.header())?,
            edges: LineFile::create(dir.join(EDGES_FILE), &["t", "ch", "count", "gap"])?,
            cycle_order: CycleOrder::default(),
            edge_order: EdgeOrder::new(meta),
        })
    }

    /// Removes the recording directory and everything in it: for a start that failed after the
    /// writer was created, so that nothing half-made is left behind.
    pub fn discard(self) -> Result<(), RecordingError> {
        let dir = self.dir.clone();
        drop(self);
        std::fs::remove_dir_all(&dir).map_err(|e| RecordingError::io(&dir, "remove", e))
    }

    /// The recording directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The optional columns of `cycles.csv`.
    pub fn columns(&self) -> CycleColumns {
        self.columns
    }

    /// Appends one row to `cycles.csv` (accepts `Cycle` or `&Cycle`).
    pub fn write_cycle(&mut self, cycle: impl Borrow<Cycle>) -> Result<(), RecordingError> {
        let c = cycle.borrow();
        self.check_cycle_columns(c)?;
        let line = self.cycles.next_line();
        self.cycle_order.accept(c.cycle, c.t, self.cycles.path(), line)?;
        let (f, cols) = (&mut self.cycles, self.columns);
        f.u64(c.cycle);
        f.u64(c.t);
        f.i64(c.ch1);
        if cols.ch2 {
            f.opt_i64(c.ch2);
        }
        if cols.u {
            f.opt_f64(c.u);
        }
        if cols.estimates {
            f.opt_f64(c.x_est);
            f.opt_f64(c.v_est);
            f.opt_f64(c.a_est);
        }
        if cols.flags {
            f.opt_u64(c.flags.map(u64::from));
        }
        if cols.lost {
            f.opt_u64(c.lost);
        }
        f.end_row()
    }

    /// Appends one row to `edges.csv` (accepts `EdgeRow` or `&EdgeRow`).
    pub fn write_edge(&mut self, edge: impl Borrow<EdgeRow>) -> Result<(), RecordingError> {
        let e = edge.borrow();
        let line = self.edges.next_line();
        self.edge_order.accept(e, self.edges.path(), line)?;
        self.edges.u64(e.t);
        self.edges.u64(u64::from(e.ch));
        self.edges.i64(e.count);
        self.edges.u64(u64::from(e.gap));
        self.edges.end_row()
    }

    /// Hands all rows written so far to the OS (cheap; no sync). After a crash of this process
    /// they survive; after a power loss only [`RecordingWriter::finish`] guarantees them.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.cycles.flush()?;
        self.edges.flush()
    }

    /// Rows of `cycles.csv` and of `edges.csv` that were accepted and then lost because
    /// handing them to the OS failed (a row refused with an error is not among them).
    pub fn lost_rows(&self) -> (u64, u64) {
        (self.cycles.lost_rows(), self.edges.lost_rows())
    }

    /// Flushes and waits until everything is on disk.
    pub fn sync(&mut self) -> Result<(), RecordingError> {
        self.cycles.sync()?;
        self.edges.sync()
    }

    /// Flushes, syncs and closes the recording.
    pub fn finish(mut self) -> Result<(), RecordingError> {
        self.sync()
    }

    fn check_cycle_columns(&self, c: &Cycle) -> Result<(), RecordingError> {
        let cols = self.columns;
        let given = [
            ("ch2", c.ch2.is_some(), cols.ch2),
            ("u", c.u.is_some(), cols.u),
            ("x_est", c.x_est.is_some(), cols.estimates),
            ("v_est", c.v_est.is_some(), cols.estimates),
            ("a_est", c.a_est.is_some(), cols.estimates),
            ("flags", c.flags.is_some(), cols.flags),
            ("lost", c.lost.is_some(), cols.lost),
        ];
        let path = || self.cycles.path().to_path_buf();
        let line = self.cycles.next_line();
        if let Some((column, ..)) = given.iter().find(|(_, some, on)| *some && !*on) {
            return Err(RecordingError::ColumnNotEnabled { path: path(), line, column });
        }
        if c.ch2.is_some() && !self.has_ch2 {
            return Err(RecordingError::UnknownChannel {
                path: path(),
                line,
                column: "ch2",
                ch: 2,
            });
        }
        Ok(())
    }
}

/// Writes `meta.toml` atomically: a temporary file, synced, renamed into place, directory synced.
fn write_meta(dir: &Path, path: &Path, meta: &Meta) -> Result<(), RecordingError> {
    let text = meta.to_toml().map_err(|e| RecordingError::BadMetaValue {
        path: path.to_path_buf(),
        line: None,
        key: "source",
        message: e.to_string(),
    })?;
    let tmp = dir.join(".meta.toml.partial");
    let mut f = File::create(&tmp).map_err(|e| RecordingError::io(&tmp, "create", e))?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_all())
        .map_err(|e| RecordingError::io(&tmp, "write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| RecordingError::io(path, "create", e))?;
    // Make the rename itself durable.
    File::open(dir).and_then(|d| d.sync_all()).map_err(|e| RecordingError::io(dir, "sync", e))
}
