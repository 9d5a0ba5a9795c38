//! What a recorder wrote, lost and refused: the figures it reports when it ends.

/// Counts of one recording, kept by [`SnapshotRecorder`](crate::SnapshotRecorder).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecorderCounts {
    /// Rows written to `cycles.csv`.
    pub cycles: u64,
    /// Rows written to `edges.csv`.
    pub edges: u64,
    /// Gaps in `cycle` (cycles the recording does not have).
    pub cycle_gaps: u64,
    /// Cycles missing in those gaps: lost cycles.
    pub lost_cycles: u64,
    /// Cycles in which the device failed (no measurement, so no row), where the writer was
    /// told of them; they are among [`RecorderCounts::lost_cycles`].
    pub device_error_cycles: u64,
    /// Cycles in which channel 1 lost transitions (more than the device keeps).
    pub lost_transition_cycles: u64,
    /// Rows of `edges.csv` marked `gap = 1`, per recording channel (1, 2).
    pub edge_gaps: [u64; 2],
    /// Device clock restarts carried over into one time line.
    pub clock_restarts: u64,
    /// Snapshots whose registers could not be decoded (their edges are missing; the next row
    /// of each channel is marked as after a gap).
    pub undecodable: u64,
    /// Rows of `cycles.csv` that could not be written.
    pub refused_cycles: u64,
    /// Rows of `edges.csv` that could not be written.
    pub refused_edges: u64,
    /// Rows of `analog.csv` that could not be written.
    pub refused_analog: u64,
    /// Why the first refused row was refused.
    pub first_refusal: Option<String>,
}

impl RecorderCounts {
    /// Rows of any file that could not be written.
    pub fn refused(&self) -> u64 {
        self.refused_cycles + self.refused_edges + self.refused_analog
    }

    /// One line for a user: what was written, what is missing and why.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} cycles and {} edges written; {} cycles lost in {} gaps ({} with a device error); \
             {} cycles with lost channel-1 transitions; edge gaps: {} on channel 1, {} on channel 2",
            self.cycles,
            self.edges,
            self.lost_cycles,
            self.cycle_gaps,
            self.device_error_cycles,
            self.lost_transition_cycles,
            self.edge_gaps[0],
            self.edge_gaps[1],
        );
        if self.clock_restarts > 0 {
            s.push_str(&format!(
                "; {} device clock restarts continued on one time line",
                self.clock_restarts
            ));
        }
        if self.undecodable > 0 {
            s.push_str(&format!("; {} undecodable snapshots", self.undecodable));
        }
        s.push_str(&format!("; {} rows could not be written", self.refused()));
        if let Some(why) = &self.first_refusal {
            s.push_str(&format!(" (first: {why})"));
        }
        s
    }
}
