//! The rows of `cycles.csv` and `edges.csv`.

/// One row of `cycles.csv`: what the daemon saw at one freeze.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cycle {
    /// Cycle number: 0, 1, 2, ...; a gap means lost cycles.
    pub cycle: u64,
    /// Freeze time, device clock ticks (unwrapped).
    pub t: u64,
    /// Count of channel 1 at the freeze (unwrapped quadrature counts).
    pub ch1: i64,
    /// Count of channel 2 at the freeze, if there is a reference encoder.
    pub ch2: Option<i64>,
    /// Command applied during the cycle, volts at the DAC.
    pub u: Option<f64>,
    /// Position estimate at the freeze time, counts.
    pub x_est: Option<f64>,
    /// Velocity estimate at the freeze time, counts/s.
    pub v_est: Option<f64>,
    /// Acceleration estimate at the freeze time, counts/s².
    pub a_est: Option<f64>,
    /// Estimate flags.
    pub flags: Option<u32>,
    /// Transitions of channel 1 the device lost before this freeze, where known.
    pub lost: Option<u64>,
}

/// One row of `edges.csv`: one stored transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct EdgeRow {
    /// Time stamp, device clock ticks (unwrapped).
    pub t: u64,
    /// Channel, 1 or 2.
    pub ch: u8,
    /// Count after the transition.
    pub count: i64,
    /// Transitions of this channel were lost just before this row: its count may differ from
    /// the channel's previous row by any amount, and it only gives a count (no position).
    pub gap: bool,
}

impl EdgeRow {
    /// A stored transition that follows the channel's previous row without a loss.
    pub const fn new(t: u64, ch: u8, count: i64) -> Self {
        Self { t, ch, count, gap: false }
    }

    /// The first row after lost transitions of its channel (`gap = 1`).
    pub const fn after_gap(t: u64, ch: u8, count: i64) -> Self {
        Self { t, ch, count, gap: true }
    }
}

/// Which optional columns of `cycles.csv` a writer writes (`cycle`, `t`, `ch1` always are).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CycleColumns {
    /// `ch2`.
    pub ch2: bool,
    /// `u`.
    pub u: bool,
    /// `x_est`, `v_est`, `a_est`.
    pub estimates: bool,
    /// `flags`.
    pub flags: bool,
    /// `lost`.
    pub lost: bool,
}

impl CycleColumns {
    /// Every optional column.
    pub const ALL: CycleColumns =
        CycleColumns { ch2: true, u: true, estimates: true, flags: true, lost: true };
    /// No optional column.
    pub const NONE: CycleColumns =
        CycleColumns { ch2: false, u: false, estimates: false, flags: false, lost: false };

    /// The header, in the order the writer writes it.
    pub(crate) fn header(&self) -> Vec<&'static str> {
        let mut h = vec!["cycle", "t", "ch1"];
        if self.ch2 {
            h.push("ch2");
        }
        if self.u {
            h.push("u");
        }
        if self.estimates {
            h.extend(["x_est", "v_est", "a_est"]);
        }
        if self.flags {
            h.push("flags");
        }
        if self.lost {
            h.push("lost");
        }
        h
    }
}
