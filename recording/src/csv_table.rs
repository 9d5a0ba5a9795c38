//! Reading a CSV file of this format fast: the whole file at once, `csv::ByteRecord`s reused,
//! cells parsed by hand, every error naming file, line and column.

use std::path::{Path, PathBuf};

use csv::ByteRecord;

use crate::order::CycleOrder;
use crate::RecordingError;

/// How strictly to treat a final line without end of line (a writer interrupted mid-row).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReadMode {
    /// Report it as [`RecordingError::Truncated`].
    #[default]
    Strict,
    /// Drop it and report it as a [`DroppedRow`]; every other error stays an error.
    Lenient,
}

/// A truncated final row dropped by a lenient read: the warning a caller should show.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}:{line}: dropped truncated final row {text:?}", path.display())]
pub struct DroppedRow {
    /// The file.
    pub path: PathBuf,
    /// 1-based line of the dropped row.
    pub line: u64,
    /// Its incomplete text.
    pub text: String,
}

/// A loaded CSV file, split into the complete lines and an incomplete tail.
pub(crate) struct CsvFile {
    pub(crate) path: PathBuf,
    bytes: Vec<u8>,
    /// Length of the part that ends in an end of line.
    complete: usize,
}

impl CsvFile {
    pub(crate) fn load(path: PathBuf) -> Result<Self, RecordingError> {
        let bytes = std::fs::read(&path).map_err(|e| RecordingError::read(&path, e))?;
        let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        Ok(Self { path, bytes, complete })
    }

    /// Number of complete lines (a capacity hint).
    pub(crate) fn line_count(&self) -> usize {
        self.bytes[..self.complete].iter().filter(|&&b| b == b'\n').count()
    }

    /// Deals with an incomplete final line per `mode`.
    pub(crate) fn tail(&self, mode: ReadMode) -> Result<Option<DroppedRow>, RecordingError> {
        let tail = &self.bytes[self.complete..];
        if tail.iter().all(u8::is_ascii_whitespace) {
            return Ok(None);
        }
        let line = self.line_count() as u64 + 1;
        let text = crate::error::excerpt(tail);
        let header_complete = self.bytes[..self.complete].iter().any(|b| !b.is_ascii_whitespace());
        if mode == ReadMode::Strict || !header_complete {
            return Err(RecordingError::Truncated { path: self.path.clone(), line, text });
        }
        Ok(Some(DroppedRow { path: self.path.clone(), line, text }))
    }

    /// The rows of the complete part, header parsed.
    pub(crate) fn rows(&self) -> Result<Rows<'_>, RecordingError> {
        let body = &self.bytes[..self.complete];
        let body = body.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(body);
        let mut reader =
            csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(body);
        let mut header = ByteRecord::new();
        let got = reader.read_byte_record(&mut header).map_err(|e| csv_error(&self.path, &e))?;
        if !got {
            return Err(RecordingError::MissingHeader { path: self.path.clone() });
        }
        let names = header.iter().map(|h| String::from_utf8_lossy(trim(h)).into_owned()).collect();
        Ok(Rows { path: &self.path, reader, names, record: ByteRecord::new() })
    }
}

/// Iterates over the data rows of a [`CsvFile`].
pub(crate) struct Rows<'a> {
    pub(crate) path: &'a Path,
    reader: csv::Reader<&'a [u8]>,
    names: Vec<String>,
    record: ByteRecord,
}

impl<'a> Rows<'a> {
    /// Index of a column; `None` if absent. Errors if the header names it twice.
    pub(crate) fn optional(&self, name: &'static str) -> Result<Option<usize>, RecordingError> {
        let mut found = self.names.iter().enumerate().filter(|(_, n)| *n == name);
        let first = found.next().map(|(i, _)| i);
        if found.next().is_some() {
            return Err(RecordingError::DuplicateColumn {
                path: self.path.to_path_buf(),
                column: name.to_string(),
            });
        }
        Ok(first)
    }

    /// Index of a required column.
    pub(crate) fn required(&self, name: &'static str) -> Result<usize, RecordingError> {
        self.optional(name)?.ok_or_else(|| RecordingError::MissingColumn {
            path: self.path.to_path_buf(),
            column: name,
        })
    }

    /// Indices of the required columns `names`; the first one missing is the error.
    pub(crate) fn required_all<const N: usize>(
        &self,
        names: [&'static str; N],
    ) -> Result<[usize; N], RecordingError> {
        let mut at = [0; N];
        for (slot, name) in at.iter_mut().zip(names) {
            *slot = self.required(name)?;
        }
        Ok(at)
    }

    /// The next non-empty row, or `None` at the end.
    pub(crate) fn next_row(&mut self) -> Result<Option<Row<'_>>, RecordingError> {
        loop {
            let got = self
                .reader
                .read_byte_record(&mut self.record)
                .map_err(|e| csv_error(self.path, &e))?;
            if !got {
                return Ok(None);
            }
            let line = self.record.position().map_or(0, |p| p.line());
            if self.record.len() == 1 && trim(&self.record[0]).is_empty() {
                continue; // a blank line
            }
            if self.record.len() != self.names.len() {
                return Err(RecordingError::FieldCount {
                    path: self.path.to_path_buf(),
                    line,
                    found: self.record.len(),
                    expected: self.names.len(),
                });
            }
            return Ok(Some(Row { path: self.path, line, record: &self.record }));
        }
    }

    /// Every remaining row, as `parse` reads it, checked in cycle order (`cycle` increasing,
    /// `t` non-decreasing: `key` gives the two); `capacity` rows are reserved.
    pub(crate) fn in_cycle_order<T>(
        mut self,
        capacity: usize,
        mut parse: impl FnMut(&Row<'_>) -> Result<T, RecordingError>,
        key: impl Fn(&T) -> (u64, u64),
    ) -> Result<Vec<T>, RecordingError> {
        let mut out = Vec::with_capacity(capacity);
        let mut order = CycleOrder::default();
        while let Some(row) = self.next_row()? {
            let item = parse(&row)?;
            let (cycle, t) = key(&item);
            order.accept(cycle, t, row.path, row.line)?;
            out.push(item);
        }
        Ok(out)
    }
}

fn csv_error(path: &Path, e: &csv::Error) -> RecordingError {
    RecordingError::Csv {
        path: path.to_path_buf(),
        line: e.position().map_or(0, |p| p.line()),
        message: e.to_string(),
    }
}

/// One data row.
pub(crate) struct Row<'r> {
    path: &'r Path,
    pub(crate) line: u64,
    record: &'r ByteRecord,
}

const U64: &str = "an unsigned 64-bit integer";
const I64: &str = "a signed 64-bit integer";
const U32: &str = "an unsigned 32-bit integer";
const U16: &str = "an unsigned 16-bit integer";
const U8: &str = "a channel number (1 or 2)";
const F64: &str = "a number";
const FLAG: &str = "0, 1 or empty";

impl Row<'_> {
    fn cell(&self, i: usize) -> &[u8] {
        trim(&self.record[i])
    }

    fn malformed(&self, i: usize, column: &'static str, expected: &'static str) -> RecordingError {
        RecordingError::Malformed {
            path: self.path.to_path_buf(),
            line: self.line,
            column,
            value: crate::error::excerpt(&self.record[i]),
            expected,
        }
    }

    pub(crate) fn u64(&self, i: usize, column: &'static str) -> Result<u64, RecordingError> {
        parse_u64(self.cell(i)).ok_or_else(|| self.malformed(i, column, U64))
    }

    pub(crate) fn i64(&self, i: usize, column: &'static str) -> Result<i64, RecordingError> {
        parse_i64(self.cell(i)).ok_or_else(|| self.malformed(i, column, I64))
    }

    pub(crate) fn f64(&self, i: usize, column: &'static str) -> Result<f64, RecordingError> {
        parse_f64(self.cell(i)).ok_or_else(|| self.malformed(i, column, F64))
    }

    pub(crate) fn u16(&self, i: usize, column: &'static str) -> Result<u16, RecordingError> {
        parse_u64(self.cell(i))
            .and_then(|v| u16::try_from(v).ok())
            .ok_or_else(|| self.malformed(i, column, U16))
    }

    pub(crate) fn channel(&self, i: usize, column: &'static str) -> Result<u8, RecordingError> {
        parse_u64(self.cell(i))
            .and_then(|v| u8::try_from(v).ok())
            .ok_or_else(|| self.malformed(i, column, U8))
    }

    /// Whether an optional column is absent or its cell empty.
    fn none(&self, i: Option<usize>) -> Option<usize> {
        i.filter(|&i| !self.cell(i).is_empty())
    }

    /// An optional cell, read by `read` (one of the readers above): `None` when the column
    /// is absent or the cell empty.
    pub(crate) fn opt<T>(
        &self,
        i: Option<usize>,
        column: &'static str,
        read: impl Fn(&Self, usize, &'static str) -> Result<T, RecordingError>,
    ) -> Result<Option<T>, RecordingError> {
        self.none(i).map(|i| read(self, i, column)).transpose()
    }

    /// An optional 0/1 cell: absent column, empty cell and `0` are `false`.
    pub(crate) fn flag(
        &self,
        i: Option<usize>,
        column: &'static str,
    ) -> Result<bool, RecordingError> {
        match self.none(i) {
            None => Ok(false),
            Some(i) => match self.cell(i) {
                b"0" => Ok(false),
                b"1" => Ok(true),
                _ => Err(self.malformed(i, column, FLAG)),
            },
        }
    }

    pub(crate) fn u32(&self, i: usize, column: &'static str) -> Result<u32, RecordingError> {
        parse_u64(self.cell(i))
            .and_then(|v| u32::try_from(v).ok())
            .ok_or_else(|| self.malformed(i, column, U32))
    }
}

fn trim(b: &[u8]) -> &[u8] {
    b.trim_ascii()
}

/// Decimal digits only (an optional leading `+`), no overflow.
fn parse_u64(b: &[u8]) -> Option<u64> {
    let digits = b.strip_prefix(b"+").unwrap_or(b);
    if digits.is_empty() || digits.len() > 20 {
        return None;
    }
    let mut v: u64 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(u64::from(d - b'0'))?;
    }
    Some(v)
}

fn parse_i64(b: &[u8]) -> Option<i64> {
    match b.strip_prefix(b"-") {
        Some(rest) if !rest.starts_with(b"+") => {
            let m = parse_u64(rest)?;
            if m == 1 << 63 {
                Some(i64::MIN)
            } else {
                i64::try_from(m).ok().map(|v| -v)
            }
        }
        Some(_) => None,
        None => i64::try_from(parse_u64(b)?).ok(),
    }
}

fn parse_f64(b: &[u8]) -> Option<f64> {
    std::str::from_utf8(b).ok()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_parse_exactly_and_reject_junk() {
        assert_eq!(parse_u64(b"0"), Some(0));
        assert_eq!(parse_u64(b"18446744073709551615"), Some(u64::MAX));
        assert_eq!(parse_u64(b"18446744073709551616"), None);
        assert_eq!(parse_u64(b"-1"), None);
        assert_eq!(parse_u64(b"1.0"), None);
        assert_eq!(parse_u64(b""), None);
        assert_eq!(parse_i64(b"-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_i64(b"9223372036854775807"), Some(i64::MAX));
        assert_eq!(parse_i64(b"9223372036854775808"), None);
        assert_eq!(parse_i64(b"-42"), Some(-42));
        assert_eq!(parse_i64(b"-+4"), None);
        assert_eq!(parse_i64(b"-"), None);
    }
}
