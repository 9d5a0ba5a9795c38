//! Positions of stored transitions, per the contract's cell convention.

use crate::EdgeRow;

/// A stored transition of one channel with its position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgePosition {
    /// Time stamp, device clock ticks.
    pub t: u64,
    /// Count after the transition.
    pub count: i64,
    /// Where the transition lies, in counts: `count - 0.5` moving up, `count + 0.5` moving down;
    /// `None` for the channel's first row, a row after a gap (`gap = 1`), or when the count did
    /// not change since the previous row (direction unknown).
    pub position: Option<f64>,
}

/// Positions of a single channel's edges, in order.
pub(crate) fn positions<'a>(edges: impl Iterator<Item = &'a EdgeRow>) -> Vec<EdgePosition> {
    let mut previous: Option<i64> = None;
    edges
        .map(|e| {
            // After lost transitions the direction into this count is unknown.
            let position = previous.filter(|_| !e.gap).and_then(|p| position(p, e.count));
            previous = Some(e.count);
            EdgePosition { t: e.t, count: e.count, position }
        })
        .collect()
}

/// Position of the transition into `count` from a previous stored count `previous`.
pub fn position(previous: i64, count: i64) -> Option<f64> {
    use std::cmp::Ordering::*;
    match count.cmp(&previous) {
        Greater => Some(count as f64 - 0.5),
        Less => Some(count as f64 + 0.5),
        Equal => None,
    }
}
