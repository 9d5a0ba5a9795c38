//! Each channel's transitions, reconstructed from the five-deep registers of consecutive raw
//! snapshots without duplicates, merged in time order, with every loss marked.

use estimator::{EstimatorError, RawPair, RegisterDecoder, Transition, REGISTER_DEPTH};
use recording::EdgeRow;
use shm_schema::{RawSnapshot, RAW_CHANNELS, TRIGGER_SKIP};

/// Edges of one snapshot: at most five per channel.
pub const MAX_EDGES: usize = REGISTER_DEPTH * RAW_CHANNELS;

/// What one snapshot added.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SnapshotEdges {
    /// New edges in device time, non-decreasing (`edges[..len]`); the first of a channel after
    /// lost transitions is marked [`EdgeRow::gap`].
    pub edges: [EdgeRow; MAX_EDGES],
    /// How many.
    pub len: usize,
    /// Per channel: the device kept fewer transitions than happened since the previous
    /// snapshot (every register new, or the device's overrun bit).
    pub lost: [bool; RAW_CHANNELS],
    /// Per channel: the fewest transitions lost before this snapshot's first new one, where
    /// the counts tell (`None` when they cannot: the channel's first snapshot, a restart).
    pub lost_transitions: [Option<u64>; RAW_CHANNELS],
}

impl SnapshotEdges {
    /// The new edges.
    pub fn edges(&self) -> &[EdgeRow] {
        &self.edges[..self.len]
    }
}

/// One register decoder per channel. The first snapshot of a channel (and the first after
/// [`SnapshotDecoder::restart`]) only primes it: its registers hold transitions from before.
/// The next stored transition after a loss, or after a restart, carries `gap = 1`.
#[derive(Debug, Clone, Default)]
pub struct SnapshotDecoder {
    decoders: [RegisterDecoder; RAW_CHANNELS],
    primed: [bool; RAW_CHANNELS],
    /// The channel's newest stored count, once one is known.
    last_count: [Option<i64>; RAW_CHANNELS],
    /// The channel's next row comes after lost transitions.
    pending_gap: [bool; RAW_CHANNELS],
}

impl SnapshotDecoder {
    /// A decoder that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the registers (a reconnected device, a restarted clock): the next snapshot
    /// primes again and each channel's next row is marked as after a gap.
    pub fn restart(&mut self) {
        let had = self.last_count.map(|c| c.is_some());
        *self = Self::new();
        self.pending_gap = had;
    }

    /// Marks each enabled channel's next row as after a gap (snapshots were lost and the
    /// registers cannot tell whether transitions went with them).
    pub fn mark_gap(&mut self) {
        self.pending_gap = self.last_count.map(|c| c.is_some());
    }

    /// The transitions of `raw` not seen in earlier snapshots.
    pub fn decode(&mut self, raw: &RawSnapshot) -> Result<SnapshotEdges, EstimatorError> {
        let mut out = SnapshotEdges {
            edges: [EdgeRow::default(); MAX_EDGES],
            len: 0,
            lost: [false; RAW_CHANNELS],
            lost_transitions: [None; RAW_CHANNELS],
        };
        for (i, ch) in raw.channels.iter().enumerate() {
            if ch.enabled == 0 {
                continue;
            }
            let pairs: [RawPair; REGISTER_DEPTH] = core::array::from_fn(|k| RawPair {
                count: ch.pairs[k].count,
                stamp: ch.pairs[k].stamp,
            });
            let mut fresh = [Transition::default(); REGISTER_DEPTH];
            let decoded = self.decoders[i].decode(&pairs, &mut fresh)?;
            let fresh = &fresh[..decoded.new];
            if !self.primed[i] {
                self.primed[i] = true;
                if let Some(newest) = fresh.last() {
                    self.last_count[i] = Some(newest.count);
                }
                continue;
            }
            let lost = decoded.overflow || ch.lost != 0;
            out.lost[i] = lost;
            let step =
                if ch.trigger_mode == TRIGGER_SKIP { u64::from(ch.skip_delay) + 1 } else { 1 };
            let pending = self.pending_gap[i];
            out.lost_transitions[i] = match (pending, lost, self.last_count[i], fresh.first()) {
                (false, false, Some(_), _) => Some(0),
                (false, true, Some(before), Some(first)) => {
                    Some(before.abs_diff(first.count).saturating_sub(step))
                }
                _ => None,
            };
            for (k, tr) in fresh.iter().enumerate() {
                let gap = k == 0 && (pending || (lost && self.last_count[i].is_some()));
                out.edges[out.len] = EdgeRow { t: tr.t, ch: i as u8 + 1, count: tr.count, gap };
                out.len += 1;
            }
            if let Some(newest) = fresh.last() {
                self.last_count[i] = Some(newest.count);
                self.pending_gap[i] = false;
            } else if lost {
                self.pending_gap[i] = true;
            }
        }
        sort_by_time(&mut out.edges[..out.len]);
        Ok(out)
    }
}

/// Insertion sort by `t` (at most ten rows; stable, so channel 1 comes first on a tie).
fn sort_by_time(edges: &mut [EdgeRow]) {
    for i in 1..edges.len() {
        let mut j = i;
        while j > 0 && edges[j - 1].t > edges[j].t {
            edges.swap(j - 1, j);
            j -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_schema::{RawChannel, RawStampPair};

    /// A channel whose registers hold the transitions `(count, t)` newest first.
    fn channel(newest_first: &[(u32, u64)]) -> RawChannel {
        let mut ch = RawChannel { enabled: 1, ..RawChannel::default() };
        for (k, &(count, stamp)) in newest_first.iter().enumerate() {
            ch.pairs[k] = RawStampPair { count, _reserved: 0, stamp };
        }
        ch
    }

    fn snapshot(ch1: RawChannel, ch2: RawChannel) -> RawSnapshot {
        RawSnapshot { channels: [ch1, ch2], ..RawSnapshot::default() }
    }

    fn rows(got: &SnapshotEdges) -> Vec<(u64, u8, i64, bool)> {
        got.edges().iter().map(|e| (e.t, e.ch, e.count, e.gap)).collect()
    }

    #[test]
    fn overlapping_registers_give_each_transition_once_merged_in_time() {
        let mut d = SnapshotDecoder::new();
        let first = snapshot(
            channel(&[(5, 50), (4, 40), (3, 30), (2, 20), (1, 10)]),
            channel(&[(9, 45), (8, 35), (7, 25), (6, 15), (5, 5)]),
        );
        assert_eq!(d.decode(&first).unwrap().len, 0, "the first only primes");
        let second = snapshot(
            channel(&[(7, 70), (6, 60), (5, 50), (4, 40), (3, 30)]),
            channel(&[(10, 65), (9, 45), (8, 35), (7, 25), (6, 15)]),
        );
        let got = d.decode(&second).unwrap();
        assert_eq!(rows(&got), [(60, 1, 6, false), (65, 2, 10, false), (70, 1, 7, false)]);
        assert_eq!(got.lost, [false, false]);
        assert_eq!(got.lost_transitions, [Some(0), Some(0)]);
        assert_eq!(d.decode(&second).unwrap().len, 0);
    }

    #[test]
    fn five_new_registers_mark_the_first_row_as_after_a_gap_with_the_loss_counted() {
        let mut d = SnapshotDecoder::new();
        let off = RawChannel::default();
        d.decode(&snapshot(channel(&[(1, 10)]), off)).unwrap();
        let all_new = channel(&[(9, 90), (8, 80), (7, 70), (6, 60), (5, 50)]);
        let got = d.decode(&snapshot(all_new, off)).unwrap();
        assert_eq!(got.len, 5);
        assert_eq!(got.lost, [true, false]);
        // From count 1 to 5: 2, 3 and 4 were never stored.
        assert_eq!(got.lost_transitions[0], Some(3));
        let gaps: Vec<bool> = got.edges().iter().map(|e| e.gap).collect();
        assert_eq!(gaps, [true, false, false, false, false]);
    }

    #[test]
    fn after_a_restart_the_next_row_of_each_channel_is_marked() {
        let mut d = SnapshotDecoder::new();
        let off = RawChannel::default();
        d.decode(&snapshot(channel(&[(3, 30), (2, 20)]), off)).unwrap();
        d.decode(&snapshot(channel(&[(4, 40), (3, 30)]), off)).unwrap();
        d.restart();
        // Primes again: nothing, then the next new transition is after a gap.
        assert_eq!(d.decode(&snapshot(channel(&[(0, 5)]), off)).unwrap().len, 0);
        let got = d.decode(&snapshot(channel(&[(1, 9), (0, 5)]), off)).unwrap();
        assert_eq!(rows(&got), [(9, 1, 1, true)]);
        assert_eq!(got.lost_transitions[0], None);
    }
}
