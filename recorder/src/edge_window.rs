//! [`EdgeWindow`]: the newest snapshot's edges, held back so that a transition the device
//! hands over one snapshot late is still written in its place in `edges.csv`'s time order.

use recording::EdgeRow;

use crate::MAX_EDGES;

/// How many rows the window holds: one snapshot's edges held plus the next snapshot's new ones.
pub const WINDOW_ROWS: usize = 2 * MAX_EDGES;

/// Edge rows not yet written, in non-decreasing `t` (a fixed array: no allocation).
///
/// A snapshot's new edges are [`EdgeWindow::push`]ed (merged in time order with those held);
/// rows up to the previous snapshot's freeze time are then [`EdgeWindow::pop_until`] written,
/// the younger ones wait for the next snapshot, which may still bring a transition older than
/// they are (a device whose newest stamp register was read a snapshot late).
#[derive(Debug, Clone, Copy)]
pub struct EdgeWindow {
    rows: [EdgeRow; WINDOW_ROWS],
    len: usize,
}

impl Default for EdgeWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl EdgeWindow {
    /// An empty window.
    pub const fn new() -> Self {
        Self { rows: [EdgeRow { t: 0, ch: 0, count: 0, gap: false }; WINDOW_ROWS], len: 0 }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Merges `row` in by `t`, after held rows of the same `t` (rows pushed in time order stay
    /// in that order). When the window is full the oldest of its rows and `row` is returned
    /// to be written first.
    pub fn push(&mut self, row: EdgeRow) -> Option<EdgeRow> {
        if self.len == WINDOW_ROWS && row.t < self.rows[0].t {
            return Some(row);
        }
        let out = (self.len == WINDOW_ROWS).then(|| self.pop_front());
        let at = self.rows[..self.len].partition_point(|r| r.t <= row.t);
        self.rows.copy_within(at..self.len, at + 1);
        self.rows[at] = row;
        self.len += 1;
        out
    }

    /// The oldest held row if its `t` is at most `t` (`None` for `t`: any).
    pub fn pop_until(&mut self, t: Option<u64>) -> Option<EdgeRow> {
        let oldest = self.rows[..self.len].first()?;
        t.is_none_or(|t| oldest.t <= t).then(|| self.pop_front())
    }

    /// Removes and returns the oldest row (the window is not empty).
    fn pop_front(&mut self) -> EdgeRow {
        let row = self.rows[0];
        self.rows.copy_within(1..self.len, 0);
        self.len -= 1;
        row
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: u64, ch: u8) -> EdgeRow {
        EdgeRow { t, ch, count: t as i64, gap: false }
    }

    #[test]
    fn rows_come_out_in_time_order_up_to_the_bound() {
        let mut w = EdgeWindow::new();
        for r in [row(10, 2), row(30, 2), row(20, 1), row(20, 2)] {
            assert_eq!(w.push(r), None);
        }
        let mut out = Vec::new();
        while let Some(r) = w.pop_until(Some(20)) {
            out.push((r.t, r.ch));
        }
        assert_eq!(out, [(10, 2), (20, 1), (20, 2)]);
        assert_eq!(w.len(), 1);
        assert_eq!(w.pop_until(None).map(|r| r.t), Some(30));
        assert!(w.is_empty() && w.pop_until(None).is_none());
    }

    #[test]
    fn a_full_window_hands_back_its_oldest_row() {
        let mut w = EdgeWindow::new();
        for t in 1..=WINDOW_ROWS as u64 {
            assert_eq!(w.push(row(t, 1)), None);
        }
        assert_eq!(w.push(row(100, 1)).map(|r| r.t), Some(1));
        assert_eq!(w.len(), WINDOW_ROWS);
        // A row older than all it holds is the oldest: it comes straight back.
        assert_eq!(w.push(row(0, 2)).map(|r| (r.t, r.ch)), Some((0, 2)));
        assert_eq!(w.pop_until(None).map(|r| r.t), Some(2));
    }
}
