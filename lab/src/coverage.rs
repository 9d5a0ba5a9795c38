//! How much of a recording an analysis could use: its gaps, where the reference is unknown,
//! and the warning when less than 90 % was usable.

use recording::Recording;
use serde::Serialize;

/// Below this fraction of the recording's time an analysis warns.
pub const WARN_BELOW: f64 = 0.9;

/// A reference gap longer than this many servo periods is not bridged: the reference is
/// unknown inside it. Shorter ones (a fast reference outrunning its registers between two
/// freezes, as it always does) are interpolated across as before.
const BRIDGE_PERIODS: f64 = 2.0;

/// What of a recording was analysed.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Coverage {
    /// Cycles the recording spans (its last cycle number + 1).
    pub cycles_spanned: u64,
    /// Rows of `cycles.csv`.
    pub cycles_present: u64,
    /// Gaps in `cycle`.
    pub cycle_gaps: usize,
    /// Rows of channel 1 after lost transitions (`gap = 1`).
    pub edge_gaps_ch1: usize,
    /// Rows of channel 2 after lost transitions (`gap = 1`).
    pub edge_gaps_ch2: usize,
    /// Rows of `cycles.csv` analysed: those outside every stretch without reference.
    pub cycles_used: u64,
    /// Seconds the recording spans: its cycles (lost ones included) at the servo rate,
    /// counted as `seconds_used` is, so that a complete recording is used to the last
    /// period (1000 cycles at 1 kHz are 1.000 s of 1.000 s, not of the 0.999 s between the
    /// first and the last freeze).
    pub seconds_total: f64,
    /// Seconds analysed: the cycles used, at the servo rate.
    pub seconds_used: f64,
}

impl Coverage {
    /// The fraction of the recording's cycles analysed (1 for an empty one). Lost cycles are
    /// not in the recording: they are reported as gaps, not counted against it.
    pub fn fraction(&self) -> f64 {
        if self.cycles_present > 0 {
            (self.cycles_used as f64 / self.cycles_present as f64).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// One line: cycles, gaps and seconds analysed.
    pub fn line(&self) -> String {
        format!(
            "analysed {} of {} cycles ({:.1} %, {:.3} s of {:.3} s; {} cycles lost in {} gaps), \
             edge gaps {} on channel 1 and {} on channel 2",
            self.cycles_used,
            self.cycles_present,
            100.0 * self.fraction(),
            self.seconds_used,
            self.seconds_total,
            self.cycles_spanned - self.cycles_present,
            self.cycle_gaps,
            self.edge_gaps_ch1,
            self.edge_gaps_ch2
        )
    }

    /// The warning to show, when less than 90 % could be used.
    pub fn warning(&self) -> Option<String> {
        (self.fraction() < WARN_BELOW).then(|| {
            format!(
                "warning: only {:.1} % of the recording could be used ({})",
                100.0 * self.fraction(),
                self.line()
            )
        })
    }
}

/// Where an analysis must not bridge: `(from, to)` tick intervals in time order, where the
/// reference (channel 2) lost transitions for longer than two servo periods (an outage, a
/// reconnect). `to` is the first row after the gap.
pub fn reference_breaks(rec: &Recording) -> Vec<(u64, u64)> {
    let period = rec.meta.clock_hz / rec.meta.servo_hz;
    rec.edge_gaps_of(2)
        .filter_map(|g| {
            let (t0, _) = g.before?;
            let long = (g.after.0.saturating_sub(t0) as f64) > BRIDGE_PERIODS * period;
            long.then_some((t0, g.after.0))
        })
        .collect()
}

/// The coverage of `rec` when the reference is unknown inside `breaks`.
pub fn coverage(rec: &Recording, breaks: &[(u64, u64)]) -> Coverage {
    let used = rec.cycles.iter().filter(|c| !in_break(breaks, c.t)).count() as u64;
    Coverage {
        cycles_spanned: rec.cycles.last().map_or(0, |c| c.cycle + 1),
        cycles_present: rec.cycles.len() as u64,
        cycle_gaps: rec.gaps.len(),
        edge_gaps_ch1: rec.edge_gaps_of(1).count(),
        edge_gaps_ch2: rec.edge_gaps_of(2).count(),
        cycles_used: used,
        seconds_total: rec.cycles.last().map_or(0, |c| c.cycle + 1) as f64 / rec.meta.servo_hz,
        seconds_used: used as f64 / rec.meta.servo_hz,
    }
}

/// Whether tick `t` lies strictly inside one of `breaks` (sorted by start).
pub fn in_break(breaks: &[(u64, u64)], t: u64) -> bool {
    let i = breaks.partition_point(|b| b.0 < t);
    i > 0 && t < breaks[i - 1].1
}
