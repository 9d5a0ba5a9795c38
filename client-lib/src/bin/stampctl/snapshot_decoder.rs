//! Each channel's transitions, reconstructed from the five-deep registers of consecutive raw
//! snapshots without duplicates, merged in time order.

use estimator::{EstimatorError, RawPair, RegisterDecoder, Transition, REGISTER_DEPTH};
use recording::EdgeRow;
use shm_schema::{RawSnapshot, FLAG_DEVICE_RECONNECTED, RAW_CHANNELS};

/// Edges of one snapshot: at most five per channel.
pub const MAX_EDGES: usize = REGISTER_DEPTH * RAW_CHANNELS;

/// What one snapshot added.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SnapshotEdges {
    /// New edges, in non-decreasing time (`edges[..len]`).
    pub edges: [EdgeRow; MAX_EDGES],
    /// How many.
    pub len: usize,
    /// Per channel: the device kept fewer transitions than happened since the previous
    /// snapshot (every register new, or the daemon's `lost` bit).
    pub lost: [bool; RAW_CHANNELS],
}

impl SnapshotEdges {
    /// The new edges.
    pub fn edges(&self) -> &[EdgeRow] {
        &self.edges[..self.len]
    }
}

/// One decoder per channel. The first snapshot of a channel (and the first after a device
/// reconnect) only primes it: its registers hold transitions from before the recording.
#[derive(Debug, Clone, Default)]
pub struct SnapshotDecoder {
    decoders: [RegisterDecoder; RAW_CHANNELS],
    primed: [bool; RAW_CHANNELS],
}

impl SnapshotDecoder {
    /// A decoder that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// The transitions of `raw` not seen in earlier snapshots.
    pub fn decode(&mut self, raw: &RawSnapshot) -> Result<SnapshotEdges, EstimatorError> {
        if raw.flags & FLAG_DEVICE_RECONNECTED != 0 {
            *self = Self::new();
        }
        let mut out = SnapshotEdges {
            edges: [EdgeRow::default(); MAX_EDGES],
            len: 0,
            lost: [false; RAW_CHANNELS],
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
            if !self.primed[i] {
                self.primed[i] = true;
                continue;
            }
            out.lost[i] = decoded.overflow || ch.lost != 0;
            for tr in &fresh[..decoded.new] {
                out.edges[out.len] = EdgeRow {
                    t: tr.t,
                    ch: i as u8 + 1,
                    count: tr.count,
                    gap: false,
                };
                out.len += 1;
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
        let mut ch = RawChannel {
            enabled: 1,
            ..RawChannel::default()
        };
        for (k, &(count, stamp)) in newest_first.iter().enumerate() {
            ch.pairs[k] = RawStampPair {
                count,
                _reserved: 0,
                stamp,
            };
        }
        ch
    }

    fn snapshot(ch1: RawChannel, ch2: RawChannel) -> RawSnapshot {
        RawSnapshot {
            channels: [ch1, ch2],
            ..RawSnapshot::default()
        }
    }

    #[test]
    fn overlapping_registers_give_each_transition_once_merged_in_time() {
        let mut d = SnapshotDecoder::new();
        let first = snapshot(
            channel(&[(5, 50), (4, 40), (3, 30), (2, 20), (1, 10)]),
            channel(&[(9, 45), (8, 35), (7, 25), (6, 15), (5, 5)]),
        );
        assert_eq!(
            d.decode(&first).unwrap().len,
            0,
            "the first snapshot only primes"
        );
        // Two new on channel 1 (60, 70), one on channel 2 (65).
        let second = snapshot(
            channel(&[(7, 70), (6, 60), (5, 50), (4, 40), (3, 30)]),
            channel(&[(10, 65), (9, 45), (8, 35), (7, 25), (6, 15)]),
        );
        let got = d.decode(&second).unwrap();
        let rows: Vec<(u64, u8, i64)> = got.edges().iter().map(|e| (e.t, e.ch, e.count)).collect();
        assert_eq!(rows, vec![(60, 1, 6), (65, 2, 10), (70, 1, 7)]);
        assert_eq!(got.lost, [false, false]);
        // Nothing new: nothing again.
        assert_eq!(d.decode(&second).unwrap().len, 0);
    }

    #[test]
    fn five_new_registers_mark_the_channel_lost() {
        let mut d = SnapshotDecoder::new();
        let off = RawChannel::default();
        d.decode(&snapshot(channel(&[(1, 10)]), off)).unwrap();
        let all_new = channel(&[(9, 90), (8, 80), (7, 70), (6, 60), (5, 50)]);
        let got = d.decode(&snapshot(all_new, off)).unwrap();
        assert_eq!(got.len, 5);
        assert_eq!(got.lost, [true, false]);
    }
}
