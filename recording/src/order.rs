//! The ordering rules of the format, shared by writer and reader so that the writer never
//! writes what the reader refuses.

use std::path::Path;

use crate::{EdgeRow, Meta, RecordingError};

/// Checks consecutive `cycles.csv` (or truth) rows: `cycle` increasing, `t` non-decreasing.
#[derive(Debug, Clone, Default)]
pub(crate) struct CycleOrder {
    last: Option<(u64, u64)>,
}

/// Cycles missing before a row, found by [`CycleOrder::accept`]: (first missing, how many).
pub(crate) type Missing = Option<(u64, u64)>;

impl CycleOrder {
    /// Accepts the row (`cycle`, `t`) at `line` or says why not; returns the cycles missing before
    /// it (a recording starts at cycle 0, so a first row with cycle 5 means 0..5 are missing).
    pub(crate) fn accept(
        &mut self,
        cycle: u64,
        t: u64,
        path: &Path,
        line: u64,
    ) -> Result<Missing, RecordingError> {
        let expected = match self.last {
            None => 0,
            Some((previous, last_t)) => {
                if cycle <= previous {
                    return Err(RecordingError::CycleOrder {
                        path: path.to_path_buf(),
                        line,
                        previous,
                        cycle,
                    });
                }
                check_time(last_t, t, path, line)?;
                previous + 1
            }
        };
        self.last = Some((cycle, t));
        Ok((cycle > expected).then(|| (expected, cycle - expected)))
    }
}

/// Checks consecutive edge rows: `t` non-decreasing, channel known, and on channels that store
/// all their transitions, counts that move by at most `skip + 1` (any amount on a row marked
/// `gap`: transitions were lost before it).
#[derive(Debug, Clone)]
pub(crate) struct EdgeOrder {
    /// Per channel (index ch-1): `None` if the channel is absent, `Some(None)` if any jump is
    /// allowed, `Some(Some(max))` otherwise.
    max_jump: [Option<Option<u64>>; 2],
    last_t: Option<u64>,
    last_count: [Option<i64>; 2],
}

impl EdgeOrder {
    pub(crate) fn new(meta: &Meta) -> Self {
        let ch2 = meta.ch2.map(|c2| if c2.all_edges { Some(1) } else { None });
        Self {
            max_jump: [Some(Some(meta.ch1.max_jump())), ch2],
            last_t: None,
            last_count: [None, None],
        }
    }

    /// Whether channel `ch` (1 or 2) is described by the meta.
    pub(crate) fn knows(&self, ch: u64) -> bool {
        matches!(ch, 1 | 2) && self.max_jump[(ch - 1) as usize].is_some()
    }

    /// Accepts `e` at `line` or says why not (the state is unchanged on refusal).
    pub(crate) fn accept(
        &mut self,
        e: &EdgeRow,
        path: &Path,
        line: u64,
    ) -> Result<(), RecordingError> {
        if !self.knows(u64::from(e.ch)) {
            return Err(RecordingError::UnknownChannel {
                path: path.to_path_buf(),
                line,
                column: "ch",
                ch: u64::from(e.ch),
            });
        }
        if let Some(last_t) = self.last_t {
            check_time(last_t, e.t, path, line)?;
        }
        let i = usize::from(e.ch - 1);
        if let (Some(previous), Some(Some(max)), false) =
            (self.last_count[i], self.max_jump[i], e.gap)
        {
            if previous.abs_diff(e.count) > max {
                return Err(RecordingError::CountJump {
                    path: path.to_path_buf(),
                    line,
                    ch: e.ch,
                    previous,
                    count: e.count,
                    max,
                });
            }
        }
        self.last_t = Some(e.t);
        self.last_count[i] = Some(e.count);
        Ok(())
    }
}

/// Time-ordered rows of the truth edges file: `t` non-decreasing and channel 1 or 2.
#[derive(Debug, Clone, Default)]
pub(crate) struct TimeOrder {
    last_t: Option<u64>,
}

impl TimeOrder {
    pub(crate) fn accept(&mut self, t: u64, path: &Path, line: u64) -> Result<(), RecordingError> {
        if let Some(last_t) = self.last_t {
            check_time(last_t, t, path, line)?;
        }
        self.last_t = Some(t);
        Ok(())
    }
}

fn check_time(previous: u64, t: u64, path: &Path, line: u64) -> Result<(), RecordingError> {
    if t < previous {
        Err(RecordingError::TimeDecreasing { path: path.to_path_buf(), line, previous, t })
    } else {
        Ok(())
    }
}
