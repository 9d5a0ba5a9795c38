//! The simulator-side tap: exactly the transitions the device stored, unwrapped.

use crate::register_map::CHANNELS;

/// One transition the device stored in its stamp registers, as `hw-sim record` writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoredTransition {
    /// Channel index: 0 for channel 1, 1 for channel 2.
    pub channel: u8,
    /// Stamp clock tick, unwrapped (the 50-bit wrap removed): never decreases.
    pub tick: u64,
    /// Quadrature count after the transition, unwrapped (the 32-bit wrap removed), including
    /// any spurious counts injected by a fault.
    pub count: i64,
}

/// The tap lost transitions because it was full: take them more often or raise
/// [`DeviceConfig::tap_capacity`](crate::DeviceConfig::tap_capacity).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("stored-transition tap overflowed: {lost} transitions lost")]
pub struct TapOverflow {
    /// Transitions dropped since the previous take.
    pub lost: u64,
}

/// A bounded buffer of stored transitions; preallocated, it never grows.
#[derive(Debug)]
pub(crate) struct Tap {
    buffer: Vec<StoredTransition>,
    capacity: usize,
    lost: u64,
}

impl Tap {
    pub(crate) fn new(capacity: usize) -> Self {
        Tap { buffer: Vec::with_capacity(capacity), capacity, lost: 0 }
    }

    #[inline]
    pub(crate) fn push(&mut self, channel: usize, tick: u64, count: i64) {
        if self.capacity == 0 {
            return;
        }
        if self.buffer.len() == self.capacity {
            self.lost += 1;
            return;
        }
        debug_assert!(channel < CHANNELS);
        self.buffer.push(StoredTransition { channel: channel as u8, tick, count });
    }

    pub(crate) fn take(&mut self, out: &mut Vec<StoredTransition>) -> Result<(), TapOverflow> {
        out.append(&mut self.buffer);
        let lost = std::mem::take(&mut self.lost);
        if lost == 0 {
            Ok(())
        } else {
            Err(TapOverflow { lost })
        }
    }
}
