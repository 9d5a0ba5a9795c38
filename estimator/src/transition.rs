//! Transitions as the device reports them, and stamps as the fit uses them.

/// One stored encoder transition, as the device reports it after unwrapping: the time
/// stamp and the count *after* the transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Transition {
    /// Time stamp, device clock ticks, unwrapped.
    pub t: u64,
    /// Quadrature count after the transition, unwrapped.
    pub count: i64,
}

/// The direction in which the shaft crossed a cell edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Direction {
    /// Counting up: the transition from `c - 1` into `c`, at position `c - 0.5`.
    #[default]
    Up,
    /// Counting down: the transition from `c + 1` into `c`, at position `c + 0.5`.
    Down,
}

impl Direction {
    /// The opposite direction.
    pub const fn reversed(self) -> Direction {
        match self {
            Direction::Up => Direction::Down,
            Direction::Down => Direction::Up,
        }
    }

    /// +1 for up, -1 for down.
    pub const fn sign(self) -> f64 {
        match self {
            Direction::Up => 1.0,
            Direction::Down => -1.0,
        }
    }
}

/// A decoded time stamp: where the transition lies and when.
///
/// The position follows the recording-format convention: count `c` is the cell centred on
/// `c`, so a transition into `c` from below lies at `c - 0.5` and one from above at
/// `c + 0.5`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Stamp {
    /// Time stamp, device clock ticks, unwrapped.
    pub t: u64,
    /// Count after the transition.
    pub count: i64,
    /// The direction of the transition.
    pub direction: Direction,
    /// Whether the direction had to be guessed (the count equalled the previous one).
    pub guessed: bool,
    /// Correction added to the edge position, counts: 0 as decoded, set from a model by
    /// [`TimeStampEstimator::estimate_corrected`](crate::TimeStampEstimator::estimate_corrected).
    pub offset: f64,
}

impl Stamp {
    /// Position of the transition, counts: the edge between the cell it left and `count`,
    /// plus [`offset`](Self::offset).
    pub fn position(&self) -> f64 {
        self.nominal_position() + self.offset
    }

    /// Position of the edge between the cell it left and `count`, counts, without
    /// [`offset`](Self::offset).
    pub fn nominal_position(&self) -> f64 {
        self.count as f64 - 0.5 * self.direction.sign()
    }

    /// Position relative to `origin`'s, counts, from the integer count difference (exact
    /// at any count, where `position() - origin.position()` loses digits beyond 2^30).
    pub fn position_from(&self, origin: &Stamp) -> f64 {
        // In i64 when it fits (always, in practice: i128 to f64 is a slow library call).
        let counts = match self.count.checked_sub(origin.count) {
            Some(d) => d as f64,
            None => (i128::from(self.count) - i128::from(origin.count)) as f64,
        };
        counts - 0.5 * (self.direction.sign() - origin.direction.sign())
            + (self.offset - origin.offset)
    }

    /// The edge crossed: `e` is the edge between counts `e - 1` and `e`, at nominal
    /// position `e - 0.5`.
    pub fn edge(&self) -> i64 {
        match self.direction {
            Direction::Up => self.count,
            Direction::Down => self.count + 1,
        }
    }
}
