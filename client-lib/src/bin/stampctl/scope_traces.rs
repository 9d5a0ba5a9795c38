//! The scope's memory: the last few seconds of each trace, and the trigger.

use std::collections::VecDeque;

use shm_schema::{EstimateSample, Units};

/// The traces, in the order they are drawn.
pub const TRACES: [&str; 4] = ["position", "velocity", "command", "wake-up latency"];

/// One received estimate, in the units shown.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    /// Seconds since the scope's first estimate (device clock).
    pub t: f64,
    /// Position, units.
    pub position: f64,
    /// The reference encoder's position in the estimated channel's units, when there is one.
    pub reference: Option<f64>,
    /// Velocity, units/s.
    pub velocity: f64,
    /// Command applied, V.
    pub command: f64,
    /// Wake-up latency, µs.
    pub latency_us: f64,
    /// The estimate's flags.
    pub flags: u32,
}

impl Point {
    /// The value of trace `k` of [`TRACES`].
    pub fn value(&self, k: usize) -> f64 {
        [self.position, self.velocity, self.command, self.latency_us][k]
    }
}

/// What starts a capture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trigger {
    /// None: the traces roll.
    Free,
    /// The position rises through this level (units).
    Level(f64),
    /// This flag bit becomes set.
    Flag(u32),
}

/// The rolling window and the single-shot trigger.
#[derive(Debug)]
pub struct Traces {
    points: VecDeque<Point>,
    capacity: usize,
    /// Shown time span, s.
    pub window: f64,
    pub trigger: Trigger,
    /// Armed, waiting for the trigger; `Some(t)` once it fired at `t`.
    pub fired_at: Option<f64>,
    pub paused: bool,
    /// The daemon's servo rate from its statistics, Hz, once they arrived.
    pub daemon_rate_hz: Option<f64>,
    start_ticks: Option<u64>,
    clock_hz: f64,
    reference_ratio: f64,
}

impl Traces {
    /// Room for `capacity` points (the longest window at the daemon's rate).
    pub fn new(capacity: usize, window: f64, clock_hz: f64, reference_ratio: f64) -> Traces {
        Traces {
            points: VecDeque::with_capacity(capacity),
            capacity,
            window,
            trigger: Trigger::Free,
            fired_at: None,
            paused: false,
            daemon_rate_hz: None,
            start_ticks: None,
            clock_hz,
            reference_ratio,
        }
    }

    /// Adds one estimate (ignored while paused); after a trigger fired, the capture stops
    /// (pauses) once 80 % of the window follows the trigger point.
    pub fn push(&mut self, e: &EstimateSample, units: &Units) {
        if self.paused {
            return;
        }
        let start = *self.start_ticks.get_or_insert(e.freeze_ticks);
        let p = Point {
            t: e.freeze_ticks.saturating_sub(start) as f64 / self.clock_hz,
            position: units.position(e.position),
            reference: (e.reference_valid == 1)
                .then(|| units.position(e.reference_count as f64 * self.reference_ratio)),
            velocity: units.rate(e.velocity),
            command: e.command_volts,
            latency_us: e.wake_latency_ns as f64 / 1000.0,
            flags: e.flags,
        };
        if self.fired_at.is_none() && self.fires(&p) {
            self.fired_at = Some(p.t);
        }
        if self.points.len() == self.capacity {
            self.points.pop_front();
        }
        self.points.push_back(p);
        if self.fired_at.is_some_and(|t0| p.t >= t0 + 0.8 * self.window) {
            self.paused = true;
        }
    }

    fn fires(&self, p: &Point) -> bool {
        let Some(prev) = self.points.back() else {
            return false;
        };
        match self.trigger {
            Trigger::Free => false,
            Trigger::Level(level) => prev.position < level && p.position >= level,
            Trigger::Flag(bit) => prev.flags & bit == 0 && p.flags & bit != 0,
        }
    }

    /// Re-arms the trigger (and resumes).
    pub fn arm(&mut self) {
        self.fired_at = None;
        self.paused = false;
    }

    /// The points inside the shown window: the newest `window` seconds, or around the
    /// trigger (20 % before it) once it fired.
    pub fn visible(&self) -> (f64, f64, Vec<Point>) {
        let end = self.points.back().map_or(0.0, |p| p.t);
        let (from, to) = match self.fired_at {
            Some(t0) => (t0 - 0.2 * self.window, t0 + 0.8 * self.window),
            None => (end - self.window, end),
        };
        let shown = self.points.iter().filter(|p| p.t >= from && p.t <= to).copied().collect();
        (from, to, shown)
    }

    /// The shown window, starting no earlier than the first point.
    pub fn visible_span(&self) -> (f64, f64, Vec<Point>) {
        let (from, to, shown) = self.visible();
        let first = shown.first().map_or(from, |p| p.t);
        (from.max(first), to.max(first + 1e-6), shown)
    }

    /// The device stamp clock, Hz.
    pub fn clock_hz(&self) -> f64 {
        self.clock_hz
    }

    /// The daemon's servo rate, Hz: from its statistics, else the median spacing of the
    /// kept points (1 kHz before two points arrived).
    pub fn rate_hz(&self) -> f64 {
        if let Some(rate) = self.daemon_rate_hz.filter(|r| *r > 0.0) {
            return rate;
        }
        let mut dt: Vec<f64> = self
            .points
            .iter()
            .zip(self.points.iter().skip(1))
            .map(|(a, b)| b.t - a.t)
            .filter(|d| *d > 0.0)
            .collect();
        if dt.is_empty() {
            return 1000.0;
        }
        let mid = dt.len() / 2;
        let (_, median, _) = dt.select_nth_unstable_by(mid, f64::total_cmp);
        1.0 / *median
    }

    /// Every point kept (for a snapshot).
    pub fn all(&self) -> impl Iterator<Item = &Point> + '_ {
        self.points.iter()
    }

    /// Error against the reference, units, of a point that has one.
    pub fn error(p: &Point) -> Option<f64> {
        p.reference.map(|r| p.position - r)
    }
}

/// A y range around `values` with 5 % room. A span below 0.1 % of the values' size is
/// widened to it, so estimate noise of 1e-4 on a value of 600 is drawn as the flat line it
/// is; an all-zero trace gets ±0.5.
pub fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| (l.min(y), h.max(y)));
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let size = lo.abs().max(hi.abs());
    let span = (hi - lo).max(1e-3 * size);
    if span == 0.0 {
        return (lo - 0.5, hi + 0.5);
    }
    let mid = 0.5 * (lo + hi);
    (mid - 0.55 * span, mid + 0.55 * span)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(k: u64, position: f64, flags: u32) -> EstimateSample {
        EstimateSample { freeze_ticks: k * 20_000, position, flags, ..EstimateSample::default() }
    }

    #[test]
    fn a_level_trigger_fires_on_the_rising_crossing_and_stops_the_capture() {
        let mut t = Traces::new(10_000, 1.0, 20e6, 0.02);
        t.trigger = Trigger::Level(5.0);
        let counts = Units::default();
        for k in 0..3000 {
            let x = if k < 1000 { 0.0 } else { 10.0 };
            t.push(&sample(k, x, 0), &counts);
        }
        assert_eq!(t.fired_at, Some(1.0));
        assert!(t.paused);
        let (from, to, shown) = t.visible();
        assert!((from - 0.8).abs() < 1e-9 && (to - 1.8).abs() < 1e-9);
        assert_eq!(shown.last().map(|p| p.t), Some(1.8));
    }

    #[test]
    fn a_flag_trigger_fires_when_the_bit_appears() {
        let mut t = Traces::new(100, 1.0, 20e6, 0.02);
        t.trigger = Trigger::Flag(1 << 1);
        let counts = Units::default();
        t.push(&sample(0, 0.0, 1 << 1), &counts); // set from the start: no edge
        t.push(&sample(1, 0.0, 0), &counts);
        assert_eq!(t.fired_at, None);
        t.push(&sample(2, 0.0, 1 << 1), &counts);
        assert_eq!(t.fired_at, Some(0.002));
    }

    #[test]
    fn flat_and_noisy_traces_get_honest_ranges() {
        assert_eq!(y_range([0.0, 0.0].into_iter()), (-0.5, 0.5));
        let (lo, hi) = y_range([630.0, 630.0001].into_iter());
        assert!(hi - lo > 0.6, "{lo}..{hi}");
        assert_eq!(y_range([0.0, 10.0].into_iter()), (-0.5, 10.5));
        assert_eq!(y_range(std::iter::empty()), (-1.0, 1.0));
    }

    #[test]
    fn the_rate_is_the_median_spacing() {
        let mut t = Traces::new(100, 1.0, 20e6, 0.02);
        assert_eq!(t.rate_hz(), 1000.0);
        let counts = Units::default();
        // 500 Hz, one cycle missing: the median spacing is still 2 ms.
        for k in [0, 2, 4, 8, 10, 12] {
            t.push(&sample(k, 0.0, 0), &counts);
        }
        assert!((t.rate_hz() - 500.0).abs() < 1e-6, "{}", t.rate_hz());
        // The daemon's own figure, once its statistics arrived, wins.
        t.daemon_rate_hz = Some(1000.0);
        assert_eq!(t.rate_hz(), 1000.0);
    }

    #[test]
    fn the_window_rolls_in_the_shown_units() {
        let mut t = Traces::new(4, 1.0, 20e6, 0.02);
        let mm = Units::new("mm", 0.5, 1.0).unwrap();
        for k in 0..6 {
            t.push(&sample(k, k as f64, 0), &mm);
        }
        let positions: Vec<f64> = t.all().map(|p| p.position).collect();
        assert_eq!(positions, [2.0, 2.5, 3.0, 3.5]);
    }
}
