//! A CSV file written in whole lines: rows are formatted into a preallocated buffer that is
//! handed to the OS only at row boundaries, so an interrupted writer leaves complete rows (and
//! at worst, on power loss, one final line without its end of line, which readers detect).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::RecordingError;

/// Buffer size; the buffer never grows because it is flushed while a whole row still fits.
const CAPACITY: usize = 64 * 1024;
/// Longest row the crate writes: at most 9 fields of at most 24 bytes (ryu's f64 maximum) plus
/// separators, with a wide margin.
const MAX_ROW: usize = 1024;

/// An open CSV file of whole lines.
#[derive(Debug)]
pub(crate) struct LineFile {
    path: PathBuf,
    file: File,
    buf: Vec<u8>,
    /// Lines written so far, header included.
    lines: u64,
    /// Whether the next field is the first of its row.
    row_start: bool,
    /// A write failed: the file may end in a partial row, so nothing more may be appended.
    broken: bool,
    /// Rows accepted (their `end_row` succeeded) and not yet handed to the OS.
    pending: u64,
    /// Rows accepted and then lost, because handing them to the OS failed.
    lost: u64,
}

impl LineFile {
    /// Creates `path` (refusing to overwrite) and writes the header straight through.
    pub(crate) fn create(path: PathBuf, header: &[&str]) -> Result<Self, RecordingError> {
        let file = create_new(&path)?;
        let mut f = Self::on(path, file);
        f.buf.extend_from_slice(header.join(",").as_bytes());
        f.end_row()?;
        f.flush()?;
        Ok(f)
    }

    /// A line file writing to the open `file` at `path`, nothing written yet.
    fn on(path: PathBuf, file: File) -> Self {
        Self {
            path,
            file,
            buf: Vec::with_capacity(CAPACITY),
            lines: 0,
            row_start: true,
            broken: false,
            pending: 0,
            lost: 0,
        }
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The 1-based line the next row will occupy.
    pub(crate) fn next_line(&self) -> u64 {
        self.lines + 1
    }

    fn sep(&mut self) {
        if !self.row_start {
            self.buf.push(b',');
        }
        self.row_start = false;
    }

    pub(crate) fn u64(&mut self, v: u64) {
        self.sep();
        self.buf.extend_from_slice(itoa::Buffer::new().format(v).as_bytes());
    }

    pub(crate) fn i64(&mut self, v: i64) {
        self.sep();
        self.buf.extend_from_slice(itoa::Buffer::new().format(v).as_bytes());
    }

    /// Shortest text that parses back to exactly `v` (`NaN`, `inf`, `-inf` included).
    pub(crate) fn f64(&mut self, v: f64) {
        self.sep();
        self.buf.extend_from_slice(ryu::Buffer::new().format(v).as_bytes());
    }

    pub(crate) fn opt_i64(&mut self, v: Option<i64>) {
        match v {
            Some(v) => self.i64(v),
            None => self.sep(),
        }
    }

    pub(crate) fn opt_u64(&mut self, v: Option<u64>) {
        match v {
            Some(v) => self.u64(v),
            None => self.sep(),
        }
    }

    pub(crate) fn opt_f64(&mut self, v: Option<f64>) {
        match v {
            Some(v) => self.f64(v),
            None => self.sep(),
        }
    }

    /// Ends the row; hands the buffer to the OS if another row might not fit. On a file a
    /// write already failed on, the row is refused (an error), never accepted and lost.
    pub(crate) fn end_row(&mut self) -> Result<(), RecordingError> {
        self.row_start = true;
        if self.broken {
            self.buf.clear();
            return Err(self.broken_error());
        }
        self.buf.push(b'\n');
        self.lines += 1;
        self.pending += 1;
        if self.buf.len() > CAPACITY - MAX_ROW {
            if let Err(e) = self.write_out() {
                // This row is refused by the error; the ones before it were accepted.
                self.lost += self.pending - 1;
                self.pending = 0;
                return Err(e);
            }
        }
        Ok(())
    }

    /// Hands all complete rows to the OS; when that fails, the rows it held are lost (counted
    /// in [`LineFile::lost_rows`]).
    pub(crate) fn flush(&mut self) -> Result<(), RecordingError> {
        if self.broken {
            self.buf.clear();
            return Err(self.broken_error());
        }
        let result = self.write_out();
        if result.is_err() {
            self.lost += self.pending;
        }
        self.pending = 0;
        result
    }

    /// Rows that were accepted and then lost because a write to the OS failed.
    pub(crate) fn lost_rows(&self) -> u64 {
        self.lost
    }

    fn write_out(&mut self) -> Result<(), RecordingError> {
        if !self.buf.is_empty() {
            let r = self.file.write_all(&self.buf);
            self.buf.clear();
            self.broken = r.is_err();
            r.map_err(|e| RecordingError::io(&self.path, "write", e))?;
        }
        self.pending = 0;
        Ok(())
    }

    fn broken_error(&self) -> RecordingError {
        let e = std::io::Error::other("an earlier write to this file failed");
        RecordingError::io(&self.path, "write", e)
    }

    /// Flushes and waits until the data is on disk.
    pub(crate) fn sync(&mut self) -> Result<(), RecordingError> {
        self.flush()?;
        self.file.sync_all().map_err(|e| RecordingError::io(&self.path, "sync", e))
    }
}

impl Drop for LineFile {
    fn drop(&mut self) {
        // Best effort for a writer dropped without `finish`: its rows are complete, keep them.
        if self.row_start {
            let _ = self.flush();
        }
    }
}

/// Opens `path` for writing, refusing to overwrite an existing file.
pub(crate) fn create_new(path: &Path) -> Result<File, RecordingError> {
    OpenOptions::new().write(true).create_new(true).open(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::AlreadyExists {
            RecordingError::AlreadyExists { path: path.to_path_buf() }
        } else {
            RecordingError::io(path, "create", e)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line file on `/dev/full`: every write to the OS fails (ENOSPC).
    fn full() -> LineFile {
        let file = OpenOptions::new().write(true).open("/dev/full").unwrap();
        LineFile::on(PathBuf::from("/dev/full"), file)
    }

    fn row(f: &mut LineFile, k: u64) -> Result<(), RecordingError> {
        f.u64(k);
        f.f64(0.5);
        f.end_row()
    }

    #[test]
    fn a_failed_flush_loses_exactly_the_rows_it_held_and_later_rows_are_refused() {
        let mut f = full();
        for k in 0..10 {
            row(&mut f, k).unwrap();
        }
        assert!(f.flush().is_err());
        assert_eq!(f.lost_rows(), 10);
        // Nothing more is accepted (and lost without a word): each row is refused.
        assert!(row(&mut f, 10).is_err());
        assert!(f.flush().is_err());
        assert_eq!(f.lost_rows(), 10);
    }

    #[test]
    fn a_full_buffer_that_cannot_be_written_refuses_its_row_and_counts_the_rest() {
        let mut f = full();
        let mut accepted = 0;
        let mut k = 0;
        while row(&mut f, k).is_ok() {
            accepted += 1;
            k += 1;
        }
        // The row that filled the buffer is refused; the ones before it were accepted, lost.
        assert!(accepted > 1000, "{accepted}");
        assert_eq!(f.lost_rows(), accepted);
        assert!(row(&mut f, k).is_err());
        assert_eq!(f.lost_rows(), accepted);
    }
}
