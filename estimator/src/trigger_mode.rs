//! Which transitions the device stores.

/// The device's time-stamp trigger mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TriggerMode {
    /// Every transition is stored.
    #[default]
    Normal,
    /// `s` transitions are not stored between two stored ones (every `(s+1)`-th is).
    Skip(u32),
    /// After a stored transition, none is stored for this many ticks; the first one after
    /// that is.
    Delay(u64),
}

impl TriggerMode {
    /// The largest count difference between two consecutive stored transitions that does
    /// not mean transitions were lost, or `None` when any difference is possible (delay mode).
    pub const fn max_step(self) -> Option<u64> {
        match self {
            TriggerMode::Normal => Some(1),
            TriggerMode::Skip(s) => Some(s as u64 + 1),
            TriggerMode::Delay(_) => None,
        }
    }
}
