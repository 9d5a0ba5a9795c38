//! Turning the device's five-deep (count, stamp) registers, read once per cycle, into the
//! stream of new transitions, without duplicates.

use crate::{CountUnwrapper, EstimatorError, TickUnwrapper, Transition};

/// How many (count, stamp) register pairs the MicroGiant keeps per channel.
pub const REGISTER_DEPTH: usize = 5;

/// One raw (count, stamp) register pair as read after a freeze.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct RawPair {
    /// The 32-bit count register.
    pub count: u32,
    /// The 50-bit stamp register (higher bits ignored).
    pub stamp: u64,
}

/// What one [`RegisterDecoder::decode`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Decoded {
    /// New transitions written to the output, oldest first.
    pub new: usize,
    /// Every register held a new transition: more may have happened than the device kept.
    pub overflow: bool,
}

/// Unwraps one channel's registers and keeps track of which stamps were already seen.
#[derive(Clone, Copy, Debug, Default)]
pub struct RegisterDecoder {
    counts: CountUnwrapper,
    ticks: TickUnwrapper,
    newest_seen: Option<u64>,
}

impl RegisterDecoder {
    /// A decoder that has seen nothing.
    pub const fn new() -> Self {
        RegisterDecoder {
            counts: CountUnwrapper::new(),
            ticks: TickUnwrapper::new(),
            newest_seen: None,
        }
    }

    /// Forgets everything (after a reconnect).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Unwraps a count read from the channel's counter register.
    pub fn unwrap_count(&mut self, raw: u32) -> i64 {
        self.counts.unwrap_signed(u64::from(raw))
    }

    /// Unwraps a time read from a 50-bit time register.
    pub fn unwrap_time(&mut self, raw: u64) -> Result<u64, EstimatorError> {
        self.ticks.unwrap_ticks(raw)
    }

    /// Decodes the register pairs (`pairs[0]` the newest) into the transitions not seen
    /// before, oldest first, in `out`.
    pub fn decode(
        &mut self,
        pairs: &[RawPair; REGISTER_DEPTH],
        out: &mut [Transition; REGISTER_DEPTH],
    ) -> Result<Decoded, EstimatorError> {
        // Unwrap newest first, so older registers are read relative to the newest.
        let mut unwrapped = [Transition::default(); REGISTER_DEPTH];
        for (slot, pair) in unwrapped.iter_mut().zip(pairs) {
            slot.t = self.ticks.unwrap_ticks(pair.stamp)?;
            slot.count = self.counts.unwrap_signed(u64::from(pair.count));
        }
        let mut new = 0;
        for tr in unwrapped.iter().rev() {
            let fresh = self.newest_seen.is_none_or(|seen| tr.t > seen);
            let ordered = new == 0 || tr.t > out[new - 1].t;
            if fresh && ordered {
                out[new] = *tr;
                new += 1;
            }
        }
        let overflow = self.newest_seen.is_some() && new == REGISTER_DEPTH;
        if new > 0 {
            self.newest_seen = Some(out[new - 1].t);
        }
        Ok(Decoded { new, overflow })
    }
}
