//! The last `N` stored transitions, decoded into positioned stamps.

use crate::{Direction, EstimatorError, Stamp, Transition, TriggerMode};

/// The largest history any estimator keeps.
pub const MAX_STAMPS: usize = 32;

/// What one [`StampHistory::push`] learned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct PushOutcome {
    /// Transitions that happened but were not stored although the trigger mode says they
    /// should have been (0 in delay mode, where this cannot be told).
    pub lost: u64,
    /// Whether the direction had to be guessed.
    pub guessed: bool,
    /// Whether the transition only primed the history (no earlier count was known, so its
    /// direction, and hence its position, is unknown: it is not kept as a stamp).
    pub primed_only: bool,
}

/// The last `N` stored transitions (`N` ≤ [`MAX_STAMPS`]), each with its position.
///
/// The direction of a transition, and so whether it lies at `count - 0.5` or `count + 0.5`,
/// comes from the most recent count known before it: the previous stored transition, or a
/// count read at a freeze after it ([`observe_count`](Self::observe_count)), whichever is
/// newer. That is right in both directions, at a reversal, and in skip and delay mode.
#[derive(Clone, Copy, Debug)]
pub struct StampHistory<const N: usize> {
    stamps: [Stamp; N],
    newest: usize,
    len: usize,
    reference: Option<Transition>,
    newest_pushed: Option<u64>,
    last_direction: Direction,
    mode: TriggerMode,
    /// Changes whenever the stamps do (a stored transition, a clear).
    generation: u64,
}

impl<const N: usize> StampHistory<N> {
    const VALID: () = assert!(N >= 1 && N <= MAX_STAMPS, "history length must be 1..=MAX_STAMPS");

    /// An empty history for a device in `mode`.
    pub const fn new(mode: TriggerMode) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::VALID;
        StampHistory {
            stamps: [Stamp {
                t: 0,
                count: 0,
                direction: Direction::Up,
                guessed: false,
                offset: 0.0,
            }; N],
            newest: 0,
            len: 0,
            reference: None,
            newest_pushed: None,
            last_direction: Direction::Up,
            mode,
            generation: 0,
        }
    }

    /// Forgets all stamps and the reference count.
    pub fn clear(&mut self) {
        let generation = self.generation.wrapping_add(1);
        *self = Self::new(self.mode);
        self.generation = generation;
    }

    /// A number that changes whenever the stamps held do: two calls that return the same
    /// number saw the same stamps.
    pub(crate) fn generation(&self) -> u64 {
        self.generation
    }

    /// The trigger mode the history decodes for.
    pub fn mode(&self) -> TriggerMode {
        self.mode
    }

    /// Number of stamps held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no stamp is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k`-th newest stamp (`k = 0` is the newest).
    pub fn newest(&self, k: usize) -> Option<&Stamp> {
        if k >= self.len {
            return None;
        }
        Some(&self.stamps[(self.newest + N - k) % N])
    }

    /// The most recent known count and when it was known.
    pub fn reference(&self) -> Option<Transition> {
        self.reference
    }

    /// Records the count read at a freeze at time `t`: it decides the direction of the
    /// next stored transition if that comes later.
    pub fn observe_count(&mut self, t: u64, count: i64) {
        match self.reference {
            Some(r) if r.t > t => {}
            _ => self.reference = Some(Transition { t, count }),
        }
    }

    /// Adds a stored transition. Transitions must come in time order.
    pub fn push(&mut self, tr: Transition) -> Result<PushOutcome, EstimatorError> {
        if let Some(newest) = self.newest_pushed {
            if tr.t < newest {
                return Err(EstimatorError::TimeWentBackwards { newest, got: tr.t });
            }
        }
        self.newest_pushed = Some(tr.t);
        let Some(reference) = self.reference.filter(|r| r.t <= tr.t) else {
            self.reference = Some(tr);
            return Ok(PushOutcome { primed_only: true, ..PushOutcome::default() });
        };
        let delta = tr.count - reference.count;
        let (direction, guessed) = match delta {
            d if d > 0 => (Direction::Up, false),
            d if d < 0 => (Direction::Down, false),
            // Back at the count we knew: the shaft reversed at least once since; one
            // reversal is likelier than two.
            _ => (self.last_direction.reversed(), true),
        };
        let lost = self.lost_between(reference, delta);
        self.store(Stamp { t: tr.t, count: tr.count, direction, guessed, offset: 0.0 });
        self.last_direction = direction;
        self.reference = Some(tr);
        Ok(PushOutcome { lost, guessed, primed_only: false })
    }

    fn lost_between(&self, reference: Transition, delta: i64) -> u64 {
        let Some(max_step) = self.mode.max_step() else {
            return 0;
        };
        // A count read at a freeze may lie between stored transitions in skip mode; only a
        // stored predecessor gives an exact step.
        let from_stamp = self.newest(0).is_some_and(|s| s.t == reference.t);
        let step = delta.unsigned_abs();
        if step > max_step && (from_stamp || self.mode == TriggerMode::Normal) {
            (step - max_step) / max_step.max(1)
        } else {
            0
        }
    }

    fn store(&mut self, stamp: Stamp) {
        self.generation = self.generation.wrapping_add(1);
        if self.len > 0 {
            self.newest = (self.newest + 1) % N;
        }
        self.stamps[self.newest] = stamp;
        self.len = (self.len + 1).min(N);
    }
}
