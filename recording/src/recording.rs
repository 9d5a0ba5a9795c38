//! [`Recording`]: the one reader of `stampd-recording/1`.

use std::path::Path;

use crate::csv_table::{CsvFile, DroppedRow, ReadMode, Row, Rows};
use crate::edge_position::{positions, EdgePosition};
use crate::files::{CYCLES_FILE, EDGES_FILE};
use crate::order::{CycleOrder, EdgeOrder};
use crate::{Cycle, EdgeRow, Meta, RecordingError};

/// Cycles missing from `cycles.csv`: `missing` cycles from `first_missing` on were lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CycleGap {
    /// The first missing cycle number.
    pub first_missing: u64,
    /// How many consecutive cycles are missing.
    pub missing: u64,
    /// The line of `cycles.csv` holding the first cycle after the gap.
    pub line: u64,
}

/// A row of `edges.csv` marked `gap = 1`: transitions of channel `ch` were lost before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EdgeGap {
    /// The channel, 1 or 2.
    pub ch: u8,
    /// Index of the row in [`Recording::edges`].
    pub index: usize,
    /// The line of `edges.csv` holding the row.
    pub line: u64,
    /// The channel's previous row before the gap, (`t`, `count`), if there was one.
    pub before: Option<(u64, i64)>,
    /// The row after the gap, (`t`, `count`).
    pub after: (u64, i64),
}

impl EdgeGap {
    /// Device ticks between the last stored transition before the gap and the first after it
    /// (`None` for a gap before the channel's first row).
    pub fn ticks(&self) -> Option<u64> {
        self.before.map(|(t, _)| self.after.0.saturating_sub(t))
    }

    /// Fewest transitions that can have been lost: the counts' difference less the one
    /// transition stored (0 when the counts say nothing, e.g. after a device reconnect).
    pub fn min_lost(&self) -> u64 {
        self.before.map_or(0, |(_, c)| c.abs_diff(self.after.1).saturating_sub(1))
    }
}

/// A whole recording in memory, checked against the contract.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// `meta.toml`.
    pub meta: Meta,
    /// `cycles.csv`, in file order.
    pub cycles: Vec<Cycle>,
    /// `edges.csv`, in file (time) order, all channels.
    pub edges: Vec<EdgeRow>,
    /// Lost cycles, in order (a recording starts at cycle 0, so a first row with cycle 5 is a gap
    /// of 5).
    pub gaps: Vec<CycleGap>,
    /// Rows of `edges.csv` after lost transitions (`gap = 1`), in order, all channels.
    pub edge_gaps: Vec<EdgeGap>,
}

impl Recording {
    /// Reads the recording in `dir` strictly: any departure from the contract, including a
    /// truncated final row, is an error naming file and line.
    pub fn read(dir: &Path) -> Result<Recording, RecordingError> {
        Self::read_with(dir, ReadMode::Strict).map(|(rec, _)| rec)
    }

    /// Reads like [`Recording::read`] but drops a truncated final row of `cycles.csv` or
    /// `edges.csv` (what a killed writer may leave), returning what was dropped as warnings.
    pub fn read_lenient(dir: &Path) -> Result<(Recording, Vec<DroppedRow>), RecordingError> {
        Self::read_with(dir, ReadMode::Lenient)
    }

    /// Reads with the given [`ReadMode`]; the warnings are empty in strict mode.
    pub fn read_with(
        dir: &Path,
        mode: ReadMode,
    ) -> Result<(Recording, Vec<DroppedRow>), RecordingError> {
        let meta = Meta::read(dir)?;
        let mut warnings = Vec::new();
        let cycles_file = CsvFile::load(dir.join(CYCLES_FILE))?;
        warnings.extend(cycles_file.tail(mode)?);
        let (cycles, gaps) = read_cycles(&cycles_file, &meta)?;
        drop(cycles_file);
        let edges_file = CsvFile::load(dir.join(EDGES_FILE))?;
        warnings.extend(edges_file.tail(mode)?);
        let (edges, edge_gaps) = read_edges(&edges_file, &meta)?;
        let rec = Recording { meta, cycles, edges, gaps, edge_gaps };
        Ok((rec, warnings))
    }

    /// The edges of channel `ch` (1 or 2), in time order.
    pub fn edges_of(&self, ch: u8) -> impl Iterator<Item = &EdgeRow> + '_ {
        self.edges.iter().filter(move |e| e.ch == ch)
    }

    /// Positions of the stored transitions of channel `ch`, per the contract: `count - 0.5` when
    /// the channel moved up into `count`, `count + 0.5` when it moved down, the direction taken
    /// from the previous row of the same channel. The first row has `None` (it only gives the
    /// starting count), and so does a row whose count equals the previous one (possible with
    /// `skip > 0`: the direction of the last transition is unknown).
    pub fn edge_positions(&self, ch: u8) -> Vec<EdgePosition> {
        positions(self.edges_of(ch))
    }

    /// The gaps of channel `ch`'s edges, in order.
    pub fn edge_gaps_of(&self, ch: u8) -> impl Iterator<Item = &EdgeGap> + '_ {
        self.edge_gaps.iter().filter(move |g| g.ch == ch)
    }

    /// Cycles lost in all cycle gaps.
    pub fn cycles_missing(&self) -> u64 {
        self.gaps.iter().map(|g| g.missing).sum()
    }

    /// One line per gap, cycles and edges, for a user to read (empty without gaps).
    pub fn gap_report(&self) -> Vec<String> {
        let s = |ticks: u64| ticks as f64 / self.meta.clock_hz;
        let cycles = self.gaps.iter().map(|g| {
            format!(
                "cycles.csv:{}: {} cycle(s) missing from cycle {}",
                g.line, g.missing, g.first_missing
            )
        });
        let edges = self.edge_gaps.iter().map(|g| {
            let (t, count) = g.after;
            match g.before {
                Some((t0, c0)) => format!(
                    "edges.csv:{}: channel {} lost transitions between t = {:.6} s (count {c0}) \
                     and t = {:.6} s (count {count}), at least {}",
                    g.line,
                    g.ch,
                    s(t0),
                    s(t),
                    g.min_lost()
                ),
                None => format!(
                    "edges.csv:{}: channel {} lost transitions before its first row (t = {:.6} s)",
                    g.line,
                    g.ch,
                    s(t)
                ),
            }
        });
        cycles.chain(edges).collect()
    }

    /// Duration covered by `cycles.csv` in seconds (first to last freeze), 0 if fewer than two.
    pub fn duration_s(&self) -> f64 {
        match (self.cycles.first(), self.cycles.last()) {
            (Some(a), Some(b)) => b.t.saturating_sub(a.t) as f64 / self.meta.clock_hz,
            _ => 0.0,
        }
    }
}

fn read_cycles(file: &CsvFile, meta: &Meta) -> Result<(Vec<Cycle>, Vec<CycleGap>), RecordingError> {
    let mut rows = file.rows()?;
    let cells = CycleCells::find(&rows)?;
    let mut cycles = Vec::with_capacity(file.line_count());
    let mut gaps = Vec::new();
    let mut order = CycleOrder::default();
    while let Some(row) = rows.next_row()? {
        let c = cells.parse(&row)?;
        if c.ch2.is_some() && meta.ch2.is_none() {
            return Err(RecordingError::UnknownChannel {
                path: file.path.clone(),
                line: row.line,
                column: "ch2",
                ch: 2,
            });
        }
        if let Some((first_missing, missing)) = order.accept(c.cycle, c.t, &file.path, row.line)? {
            gaps.push(CycleGap { first_missing, missing, line: row.line });
        }
        cycles.push(c);
    }
    Ok((cycles, gaps))
}

/// Where each column of `cycles.csv` is in this file's header.
struct CycleCells {
    cycle: usize,
    t: usize,
    ch1: usize,
    ch2: Option<usize>,
    u: Option<usize>,
    x_est: Option<usize>,
    v_est: Option<usize>,
    a_est: Option<usize>,
    flags: Option<usize>,
    lost: Option<usize>,
}

impl CycleCells {
    fn find(rows: &Rows<'_>) -> Result<Self, RecordingError> {
        Ok(Self {
            cycle: rows.required("cycle")?,
            t: rows.required("t")?,
            ch1: rows.required("ch1")?,
            ch2: rows.optional("ch2")?,
            u: rows.optional("u")?,
            x_est: rows.optional("x_est")?,
            v_est: rows.optional("v_est")?,
            a_est: rows.optional("a_est")?,
            flags: rows.optional("flags")?,
            lost: rows.optional("lost")?,
        })
    }

    fn parse(&self, row: &Row<'_>) -> Result<Cycle, RecordingError> {
        Ok(Cycle {
            cycle: row.u64(self.cycle, "cycle")?,
            t: row.u64(self.t, "t")?,
            ch1: row.i64(self.ch1, "ch1")?,
            ch2: row.opt(self.ch2, "ch2", Row::i64)?,
            u: row.opt(self.u, "u", Row::f64)?,
            x_est: row.opt(self.x_est, "x_est", Row::f64)?,
            v_est: row.opt(self.v_est, "v_est", Row::f64)?,
            a_est: row.opt(self.a_est, "a_est", Row::f64)?,
            flags: row.opt(self.flags, "flags", Row::u32)?,
            lost: row.opt(self.lost, "lost", Row::u64)?,
        })
    }
}

fn read_edges(file: &CsvFile, meta: &Meta) -> Result<(Vec<EdgeRow>, Vec<EdgeGap>), RecordingError> {
    let mut rows = file.rows()?;
    let [c_t, c_ch, c_count] = rows.required_all(["t", "ch", "count"])?;
    let c_gap = rows.optional("gap")?;
    let mut edges = Vec::with_capacity(file.line_count());
    let mut gaps = Vec::new();
    let mut last: [Option<(u64, i64)>; 2] = [None, None];
    let mut order = EdgeOrder::new(meta);
    while let Some(row) = rows.next_row()? {
        let e = EdgeRow {
            t: row.u64(c_t, "t")?,
            ch: row.channel(c_ch, "ch")?,
            count: row.i64(c_count, "count")?,
            gap: row.flag(c_gap, "gap")?,
        };
        order.accept(&e, &file.path, row.line)?;
        // `accept` knows the channel: 1 or 2.
        let slot = &mut last[usize::from(e.ch.clamp(1, 2) - 1)];
        if e.gap {
            gaps.push(EdgeGap {
                ch: e.ch,
                index: edges.len(),
                line: row.line,
                before: *slot,
                after: (e.t, e.count),
            });
        }
        *slot = Some((e.t, e.count));
        edges.push(e);
    }
    Ok((edges, gaps))
}
