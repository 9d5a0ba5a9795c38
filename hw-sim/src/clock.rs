//! Where "now" comes from: a virtual clock the caller advances, or the host's monotonic clock.

use std::time::Instant;

/// A source of true time for a [`Simulator`](crate::Simulator): before each register access
/// the simulator brings the world up to [`Clock::now_s`].
pub trait Clock {
    /// Seconds since the clock's origin; never decreases.
    fn now_s(&self) -> f64;
}

/// A clock that moves only when the caller moves it: fully deterministic.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VirtualClock {
    now_s: f64,
}

impl VirtualClock {
    /// A clock at time zero.
    pub fn new() -> Self {
        VirtualClock::default()
    }

    /// Moves the clock forward by `dt_s` (a negative or non-finite step is ignored).
    pub fn advance(&mut self, dt_s: f64) {
        if dt_s.is_finite() && dt_s > 0.0 {
            self.now_s += dt_s;
        }
    }

    /// Sets the clock to `t_s` if that is later than now (time never goes back).
    pub fn set(&mut self, t_s: f64) {
        if t_s > self.now_s && t_s.is_finite() {
            self.now_s = t_s;
        }
    }
}

impl Clock for VirtualClock {
    fn now_s(&self) -> f64 {
        self.now_s
    }
}

/// Real time: seconds of `CLOCK_MONOTONIC` (via [`Instant`]) since the clock was created.
#[derive(Clone, Copy, Debug)]
pub struct MonotonicClock {
    origin: Instant,
}

impl MonotonicClock {
    /// A clock whose origin is now.
    pub fn new() -> Self {
        MonotonicClock { origin: Instant::now() }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        MonotonicClock::new()
    }
}

impl Clock for MonotonicClock {
    fn now_s(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }
}
