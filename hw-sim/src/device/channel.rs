//! One time-stamping channel: the 32-bit counter and its five (count, stamp) registers.

use super::config::{ChannelConfig, StorageMode};
use crate::register_map::{
    STAMP_SLOTS, STATUS_ENABLE, STATUS_NEW, STATUS_OVERRUN, STATUS_WRITABLE,
};

/// One stamp register pair: the count after a stored transition and its tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Slot {
    /// Quadrature count, unwrapped (the register shows the low 32 bits).
    pub(crate) count: i64,
    /// Stamp tick, unwrapped (the registers show the low 50 bits).
    pub(crate) tick: u64,
}

/// The live (unfrozen) state of one channel.
#[derive(Clone, Debug)]
pub(crate) struct Channel {
    /// Counter, unwrapped: the plant's count plus `offset`.
    count: i64,
    /// Spurious counts added by glitches.
    offset: i64,
    /// Stamp registers, newest first.
    slots: [Slot; STAMP_SLOTS],
    mode: StorageMode,
    skip_delay: u16,
    /// Writable status bits (bit 0: enable).
    status: u16,
    /// Stamp ticks per unit of the delay register.
    ticks_per_delay_unit: f64,
    /// Delay of the current register value, ticks.
    delay_ticks: u64,
    /// Transitions still to skip before the next store (skip mode).
    to_skip: u16,
    /// Unwrapped tick before which nothing is stored (delay mode).
    delay_until: u64,
    /// Transitions stored since the previous freeze.
    stored_since_freeze: u32,
}

impl Channel {
    pub(crate) fn new(config: &ChannelConfig, ticks_per_delay_unit: f64) -> Self {
        let mut channel = Channel {
            count: 0,
            offset: 0,
            slots: [Slot::default(); STAMP_SLOTS],
            mode: config.mode,
            skip_delay: 0,
            status: if config.enabled { STATUS_ENABLE } else { 0 },
            ticks_per_delay_unit,
            delay_ticks: 0,
            to_skip: 0,
            delay_until: 0,
            stored_since_freeze: 0,
        };
        channel.set_skip_delay(config.skip_delay);
        channel
    }

    /// The counter, unwrapped.
    pub(crate) fn count(&self) -> i64 {
        self.count
    }

    /// The stamp registers, newest first.
    pub(crate) fn slots(&self) -> &[Slot; STAMP_SLOTS] {
        &self.slots
    }

    /// Sets the counter to the plant's count without a transition.
    pub(crate) fn set_plant_count(&mut self, plant_count: i64) {
        self.count = plant_count + self.offset;
    }

    /// A transition of the encoder to `plant_count` at `tick`; true when it was stored.
    #[inline]
    pub(crate) fn transition(&mut self, plant_count: i64, tick: u64) -> bool {
        self.count = plant_count + self.offset;
        self.offer(tick)
    }

    /// A spurious jump of the counter; true when it was stored.
    pub(crate) fn glitch(&mut self, jump: i32, stamped: bool, tick: u64) -> bool {
        self.offset += i64::from(jump);
        self.count += i64::from(jump);
        stamped && self.offer(tick)
    }

    /// Stores the current count at `tick` if the storage mode lets it through.
    #[inline]
    fn offer(&mut self, tick: u64) -> bool {
        if self.status & STATUS_ENABLE == 0 {
            return false;
        }
        let store = match self.mode {
            StorageMode::Normal => true,
            StorageMode::Skip => {
                if self.to_skip == 0 {
                    self.to_skip = self.skip_delay;
                    true
                } else {
                    self.to_skip -= 1;
                    false
                }
            }
            StorageMode::Delay => {
                if tick >= self.delay_until {
                    self.delay_until = tick + self.delay_ticks;
                    true
                } else {
                    false
                }
            }
        };
        if store {
            // An unrolled shift of five slots; `copy_within` would call memmove.
            for k in (1..STAMP_SLOTS).rev() {
                self.slots[k] = self.slots[k - 1];
            }
            self.slots[0] = Slot { count: self.count, tick };
            self.stored_since_freeze = self.stored_since_freeze.saturating_add(1);
        }
        store
    }

    /// Restarts the skip / delay pattern: the next transition is stored.
    fn restart_pattern(&mut self) {
        self.to_skip = 0;
        self.delay_until = 0;
    }

    pub(crate) fn mode_word(&self) -> u16 {
        self.mode.register()
    }

    /// Writes the trigger mode select register; false when the value is not a mode.
    pub(crate) fn set_mode_word(&mut self, value: u16) -> bool {
        let Some(mode) = StorageMode::from_register(value) else {
            return false;
        };
        self.mode = mode;
        self.restart_pattern();
        true
    }

    pub(crate) fn skip_delay(&self) -> u16 {
        self.skip_delay
    }

    pub(crate) fn set_skip_delay(&mut self, value: u16) {
        self.skip_delay = value;
        // The device counts its own ticks, so the delay is a whole number of them.
        self.delay_ticks = (f64::from(value) * self.ticks_per_delay_unit).round() as u64;
        self.restart_pattern();
    }

    /// The writable status bits.
    pub(crate) fn status_word(&self) -> u16 {
        self.status
    }

    pub(crate) fn set_status_word(&mut self, value: u16) {
        let was_enabled = self.status & STATUS_ENABLE != 0;
        self.status = value & STATUS_WRITABLE;
        if !was_enabled && self.status & STATUS_ENABLE != 0 {
            self.restart_pattern();
        }
    }

    /// The read-only status bits at a freeze; starts the next inter-freeze interval.
    pub(crate) fn latch_status(&mut self) -> u16 {
        let stored = std::mem::take(&mut self.stored_since_freeze);
        let mut bits = 0;
        if stored > 0 {
            bits |= STATUS_NEW;
        }
        if stored as usize > STAMP_SLOTS {
            bits |= STATUS_OVERRUN;
        }
        bits
    }
}
