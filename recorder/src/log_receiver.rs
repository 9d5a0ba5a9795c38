//! [`LogReceiver`]: what `stampctl log` does with the samples it receives, before the
//! recorder writes them — pairing each raw snapshot with its estimate and accounting for
//! every snapshot the logger missed and every cycle the daemon skipped.
//!
//! It is a library type (not the binary's) so the lockstep fault tests drive exactly the
//! logger's pairing and accounting on the daemon's real services.

use shm_schema::{EstimateSample, RawSnapshot};

/// Estimates kept to pair with their raw snapshot (by cycle): as deep as the daemon's raw
/// buffer, so an estimate that arrived is never overwritten before its snapshot is taken.
pub const PAIRING: usize = 4096;

/// Where the samples come from (the client library's `Client` in `stampctl log`).
pub trait SampleSource {
    /// The source's error.
    type Error;
    /// The oldest raw snapshot not received yet.
    fn receive_raw(&mut self) -> Result<Option<RawSnapshot>, Self::Error>;
    /// The oldest estimate not received yet.
    fn receive_estimate(&mut self) -> Result<Option<EstimateSample>, Self::Error>;
}

/// One raw snapshot with its estimate, ready for the recorder.
#[derive(Debug, Clone, Copy)]
pub struct Paired {
    /// The raw snapshot.
    pub raw: RawSnapshot,
    /// Its estimate (same cycle), when it was received.
    pub estimate: Option<EstimateSample>,
    /// Raw snapshots the logger lost just before this one (a gap in the sequence).
    pub lost_before: u64,
}

/// What the receiver saw.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// Raw snapshots received.
    pub snapshots: u64,
    /// Gaps in the raw sequence (snapshots the logger lost: it fell behind the daemon's
    /// buffer).
    pub gaps: u64,
    /// Snapshots missing in those gaps.
    pub missing: u64,
    /// Raw snapshots without their estimate (written with empty estimate columns).
    pub unpaired: u64,
    /// Cycles the daemon published no snapshot for (its overruns skip cycles; a failed
    /// device read has no snapshot): gaps in the cycle numbers the logger did not cause.
    pub skipped_by_daemon: u64,
}

/// How a pass over the pending samples ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Nothing more is pending.
    Drained {
        /// Snapshots handed on in this pass.
        received: u64,
    },
    /// The pass stopped after its `max` snapshots (more may be pending).
    Full,
    /// The daemon restarted (its sequence went back): a new run, so the recording ends.
    DaemonRestarted {
        /// The last sequence number before.
        previous: u64,
        /// The sequence number that went back.
        sequence: u64,
    },
}

/// Pairs raw snapshots with their estimates and counts what is missing; see the module docs.
#[derive(Debug)]
pub struct LogReceiver {
    pairing: Vec<Option<EstimateSample>>,
    last_seq: Option<u64>,
    last_cycle: Option<u64>,
    got: Received,
}

impl Default for LogReceiver {
    fn default() -> Self {
        Self::new()
    }
}

impl LogReceiver {
    /// A receiver that has seen nothing (allocates its pairing table once, here).
    pub fn new() -> Self {
        LogReceiver {
            pairing: vec![None; PAIRING],
            last_seq: None,
            last_cycle: None,
            got: Received::default(),
        }
    }

    /// What was received so far.
    pub fn received(&self) -> Received {
        self.got
    }

    /// Receives everything pending (at most `max` raw snapshots): the estimates first, then
    /// each raw snapshot paired with its estimate and handed to `write`. Every snapshot
    /// received is handed on, the first one included (the client subscribes to estimates
    /// before raw snapshots, so the first snapshot's estimate is there too).
    pub fn receive_pending<S: SampleSource>(
        &mut self,
        source: &mut S,
        max: u64,
        mut write: impl FnMut(Paired),
    ) -> Result<Pass, S::Error> {
        self.drain_estimates(source)?;
        let mut received = 0;
        while received < max {
            let Some(raw) = source.receive_raw()? else {
                return Ok(Pass::Drained { received });
            };
            if let Some(previous) = self.last_seq.filter(|p| raw.sequence <= *p) {
                return Ok(Pass::DaemonRestarted { previous, sequence: raw.sequence });
            }
            if !self.has_estimate(raw.cycle) {
                // Its estimate may have come after the last drain.
                self.drain_estimates(source)?;
            }
            write(self.pair(raw));
            received += 1;
        }
        Ok(Pass::Full)
    }

    fn drain_estimates<S: SampleSource>(&mut self, source: &mut S) -> Result<(), S::Error> {
        while let Some(e) = source.receive_estimate()? {
            self.pairing[slot(e.cycle)] = Some(e);
        }
        Ok(())
    }

    fn has_estimate(&self, cycle: u64) -> bool {
        self.pairing[slot(cycle)].is_some_and(|e| e.cycle == cycle)
    }

    /// Accounts for `raw` (after the restart check) and pairs it.
    fn pair(&mut self, raw: RawSnapshot) -> Paired {
        let lost_before = self.last_seq.map_or(0, |p| raw.sequence - p - 1);
        if let Some(prev_cycle) = self.last_cycle {
            let skipped = raw.cycle.saturating_sub(prev_cycle + 1);
            self.got.skipped_by_daemon += skipped.saturating_sub(lost_before);
        }
        if lost_before > 0 {
            self.got.gaps += 1;
            self.got.missing += lost_before;
        }
        self.last_seq = Some(raw.sequence);
        self.last_cycle = Some(raw.cycle);
        self.got.snapshots += 1;
        let estimate = self.pairing[slot(raw.cycle)].filter(|e| e.cycle == raw.cycle);
        if estimate.is_none() {
            self.got.unpaired += 1;
        }
        Paired { raw, estimate, lost_before }
    }
}

fn slot(cycle: u64) -> usize {
    (cycle % PAIRING as u64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Queue {
        raws: Vec<RawSnapshot>,
        estimates: Vec<EstimateSample>,
    }

    impl SampleSource for Queue {
        type Error = ();
        fn receive_raw(&mut self) -> Result<Option<RawSnapshot>, ()> {
            Ok((!self.raws.is_empty()).then(|| self.raws.remove(0)))
        }
        fn receive_estimate(&mut self) -> Result<Option<EstimateSample>, ()> {
            Ok((!self.estimates.is_empty()).then(|| self.estimates.remove(0)))
        }
    }

    fn raw(sequence: u64, cycle: u64) -> RawSnapshot {
        RawSnapshot { sequence, cycle, ..RawSnapshot::default() }
    }

    fn estimate(cycle: u64) -> EstimateSample {
        EstimateSample { cycle, ..EstimateSample::default() }
    }

    #[test]
    fn lost_snapshots_and_skipped_cycles_are_told_apart() {
        // Cycles 0, 1, then the daemon skipped 2-3 (sequence continues), then the logger
        // lost sequence 3-4 (cycles 5, 6), then cycle 7.
        let mut q = Queue {
            raws: vec![raw(0, 0), raw(1, 1), raw(2, 4), raw(5, 7)],
            estimates: [0, 1, 4, 7].map(estimate).to_vec(),
        };
        let mut r = LogReceiver::new();
        let mut out = Vec::new();
        let pass = r.receive_pending(&mut q, 100, |p| out.push(p)).unwrap();
        assert_eq!(pass, Pass::Drained { received: 4 });
        assert_eq!(out.iter().map(|p| p.lost_before).collect::<Vec<_>>(), [0, 0, 0, 2]);
        assert!(out.iter().all(|p| p.estimate.is_some()));
        let got = r.received();
        assert_eq!(
            (got.snapshots, got.gaps, got.missing, got.skipped_by_daemon, got.unpaired),
            (4, 1, 2, 2, 0)
        );
    }

    #[test]
    fn the_first_snapshot_is_recorded_even_without_its_estimate() {
        let mut q = Queue { raws: vec![raw(0, 10), raw(1, 11)], estimates: vec![estimate(11)] };
        let mut r = LogReceiver::new();
        let mut out = Vec::new();
        r.receive_pending(&mut q, 100, |p| out.push(p)).unwrap();
        assert_eq!(out.len(), 2);
        assert!(out[0].estimate.is_none() && out[1].estimate.is_some());
        assert_eq!(r.received().unpaired, 1);
    }

    #[test]
    fn a_sequence_that_goes_back_is_a_restarted_daemon_and_a_pass_is_bounded() {
        let mut q = Queue { raws: vec![raw(5, 5), raw(6, 6), raw(0, 0)], estimates: vec![] };
        let mut r = LogReceiver::new();
        assert_eq!(r.receive_pending(&mut q, 1, |_| {}).unwrap(), Pass::Full);
        let pass = r.receive_pending(&mut q, 100, |_| {}).unwrap();
        assert_eq!(pass, Pass::DaemonRestarted { previous: 6, sequence: 0 });
    }
}
