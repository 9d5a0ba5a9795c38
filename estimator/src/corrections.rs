//! Corrections from a model of the encoder and the shaft: what the estimator adds to the
//! stamps (and to its estimate) so that it estimates the reference's position, not the
//! imperfect encoder's reading.
//!
//! Every correction is *added* to a measured position to give the reference position.
//! Built once (the only allocation is the per-edge table, at construction); every method
//! used per stamp or per cycle is allocation-free and O(1).

use crate::{EstimatorError, Stamp};

/// What the shaft is doing, as the dynamic corrections need it; known at run time.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Operating {
    /// Command applied in this cycle, volts (0 without one).
    pub command: f64,
    /// Acceleration, counts/s² (for example the previous estimates', smoothed).
    pub acceleration: f64,
    /// Which side of the play the motor drives: +1 or -1 (0: unknown), as the `model`
    /// crate's `SideTracker` follows it.
    pub side: f64,
    /// Which way the shaft last moved: +1 or -1 (0: unknown), for play whose side follows
    /// the motion (a friction-dominated load): a side tracker on the velocity (the model crate's `SideTracker`).
    pub motion_side: f64,
    /// Rate of change of the command, V/s (0 without one).
    pub command_rate: f64,
}

/// Corrections of channel-1 stamps, preallocated for one encoder resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct Corrections {
    counts_per_rev: u32,
    edges: Box<[f64]>,
    delay_s: f64,
    per_volt: f64,
    per_acceleration: f64,
    half_gap: f64,
    half_gap_motion: f64,
    scale: f64,
    drift_ppm: f64,
    shift_limit: f64,
}

/// The smallest width, counts, a corrected cell may have (corrections must keep the
/// transitions in order).
const MIN_CELL: f64 = 0.05;

impl Corrections {
    /// No correction, for an encoder of `counts_per_rev` counts (allocates the edge table).
    pub fn new(counts_per_rev: u32) -> Result<Self, EstimatorError> {
        if counts_per_rev == 0 {
            return Err(EstimatorError::BadParameter);
        }
        Ok(Corrections {
            counts_per_rev,
            edges: vec![0.0; counts_per_rev as usize].into_boxed_slice(),
            delay_s: 0.0,
            per_volt: 0.0,
            per_acceleration: 0.0,
            half_gap: 0.0,
            half_gap_motion: 0.0,
            scale: 0.0,
            drift_ppm: 0.0,
            shift_limit: 0.5 * f64::from(counts_per_rev),
        })
    }

    /// Counts per revolution of the corrected encoder.
    pub fn counts_per_rev(&self) -> u32 {
        self.counts_per_rev
    }

    /// Sets the correction of every edge over a revolution: `values[e]` is added to the
    /// position of edge `e` (between counts `e - 1` and `e`, nominally at `e - 0.5`),
    /// repeated every revolution. `values` must hold `counts_per_rev` finite entries that
    /// keep every cell at least 0.05 counts wide.
    pub fn set_edges(&mut self, values: &[f64]) -> Result<(), EstimatorError> {
        let n = values.len();
        if n != self.edges.len() || values.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::BadParameter);
        }
        let narrow = (0..n).any(|e| 1.0 + values[(e + 1) % n] - values[e] < MIN_CELL);
        if narrow {
            return Err(EstimatorError::BadParameter);
        }
        self.edges.copy_from_slice(values);
        Ok(())
    }

    /// Sets the delay of the stamps behind the reference, seconds: the estimate moves
    /// ahead by velocity × delay.
    pub fn set_delay(&mut self, seconds: f64) -> Result<(), EstimatorError> {
        self.delay_s = finite(seconds)?;
        Ok(())
    }

    /// Sets the torsion corrections: counts added per volt of command and per count/s² of
    /// acceleration.
    pub fn set_torsion(
        &mut self,
        per_volt: f64,
        per_acceleration: f64,
    ) -> Result<(), EstimatorError> {
        self.per_volt = finite(per_volt)?;
        self.per_acceleration = finite(per_acceleration)?;
        Ok(())
    }

    /// Sets the play correction: `half_gap` counts times [`Operating::side`] is added.
    pub fn set_backlash(&mut self, half_gap: f64) -> Result<(), EstimatorError> {
        self.half_gap = finite(half_gap)?;
        Ok(())
    }

    /// Sets the correction of play whose side follows the motion: `half_gap` counts times
    /// [`Operating::motion_side`] is added.
    pub fn set_hysteresis(&mut self, half_gap: f64) -> Result<(), EstimatorError> {
        self.half_gap_motion = finite(half_gap)?;
        Ok(())
    }

    /// Sets the scale correction: `scale` times the estimated position (and velocity) is
    /// added (a line count or gear ratio not as declared; `|scale| < 0.5`).
    pub fn set_scale(&mut self, scale: f64) -> Result<(), EstimatorError> {
        self.scale = finite_below(scale, 0.5)?;
        Ok(())
    }

    /// The scale correction per count of position.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Sets the stamp clock's error, ppm (positive: the clock runs fast).
    pub fn set_clock_drift(&mut self, ppm: f64) -> Result<(), EstimatorError> {
        self.drift_ppm = finite_below(ppm, 1e5)?;
        Ok(())
    }

    /// Sets the bound on the dynamic correction's shift of an estimate, counts (default:
    /// half a revolution, beyond which a position is ambiguous anyway): a larger shift is
    /// clamped and flagged [`Flags::CORRECTION_CLAMPED`](crate::Flags::CORRECTION_CLAMPED).
    pub fn set_shift_limit(&mut self, counts: f64) -> Result<(), EstimatorError> {
        if !(counts.is_finite() && counts >= 0.0) {
            return Err(EstimatorError::BadParameter);
        }
        self.shift_limit = counts;
        Ok(())
    }

    /// The bound on the dynamic correction's shift of an estimate, counts.
    pub fn shift_limit(&self) -> f64 {
        self.shift_limit
    }

    /// The shift of an estimate moving at `velocity` counts/s under `op`: the dynamic
    /// correction plus velocity × delay, clamped to ±[`shift_limit`](Self::shift_limit) (0
    /// when not finite); `true` when it was clamped.
    #[inline]
    pub fn shift(&self, op: &Operating, velocity: f64) -> (f64, bool) {
        let shift = self.dynamic(op) + velocity * self.delay_s;
        if !shift.is_finite() {
            return (0.0, true);
        }
        let bounded = shift.clamp(-self.shift_limit, self.shift_limit);
        (bounded, bounded != shift)
    }

    /// The correction added to the position of edge `edge` (between `edge - 1` and `edge`).
    #[inline]
    pub fn edge(&self, edge: i64) -> f64 {
        let k = edge.rem_euclid(i64::from(self.counts_per_rev)) as usize;
        self.edges[k]
    }

    /// The correction of a stamp's position: that of the edge it crossed.
    #[inline]
    pub fn stamp(&self, stamp: &Stamp) -> f64 {
        self.edge(stamp.edge())
    }

    /// The delay of the stamps behind the reference, seconds.
    pub fn delay(&self) -> f64 {
        self.delay_s
    }

    /// The correction that depends on the operating condition, counts: torsion and play.
    #[inline]
    pub fn dynamic(&self, op: &Operating) -> f64 {
        self.per_volt * op.command
            + self.per_acceleration * op.acceleration
            + self.half_gap * op.side
            + self.half_gap_motion * op.motion_side
    }

    /// The rate of the dynamic corrections and the delay's lead, counts/s: what the
    /// velocity needs so that it is the derivative of the corrected position. The play's
    /// steps are instants and add nothing between them; the acceleration term's rate would
    /// need the jerk, which differences of estimated velocities cannot give (on an hw-sim
    /// recording they made the velocity error ten times worse), so it is left out.
    #[inline]
    pub fn dynamic_rate(&self, op: &Operating) -> f64 {
        self.per_volt * op.command_rate + self.delay_s * op.acceleration
    }

    /// The velocity before the corrections of
    /// [`estimate_corrected`](crate::TimeStampEstimator::estimate_corrected), for `corrected`
    /// under `op`: what a
    /// caller feeds back into the acceleration it tracks (so the corrections do not feed on
    /// themselves).
    #[inline]
    pub fn uncorrected_velocity(&self, op: &Operating, corrected: f64) -> f64 {
        let rate = self.dynamic_rate(op);
        (corrected - if rate.is_finite() { rate } else { 0.0 }) / (1.0 + self.scale)
    }

    /// The true stamp clock frequency for a nominal one: `nominal · (1 + ppm · 10⁻⁶)`.
    pub fn clock_hz(&self, nominal: f64) -> f64 {
        nominal * (1.0 + self.drift_ppm * 1e-6)
    }

    /// The map between nominal and corrected positions around the cell of `count`.
    #[inline]
    pub fn cell(&self, count: i64) -> CellMap {
        let low = self.edge(count);
        let high = self.edge(count + 1);
        CellMap {
            low_nominal: count as f64 - 0.5,
            low_true: count as f64 - 0.5 + low,
            slope: 1.0 + high - low,
        }
    }
}

fn finite(v: f64) -> Result<f64, EstimatorError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(EstimatorError::BadParameter)
    }
}

/// `v` when it is finite and `|v| < limit`.
fn finite_below(v: f64, limit: f64) -> Result<f64, EstimatorError> {
    finite(v).and_then(|v| if v.abs() < limit { Ok(v) } else { Err(EstimatorError::BadParameter) })
}

/// The piecewise-linear map between nominal positions (what the counts say) and corrected
/// ones over one cell: the cell's edges map to their corrected positions, linearly between,
/// and with slope 1 beyond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellMap {
    low_nominal: f64,
    low_true: f64,
    slope: f64,
}

impl CellMap {
    /// The identity map (no corrections) for the cell of `count`.
    pub fn identity(count: i64) -> Self {
        CellMap { low_nominal: count as f64 - 0.5, low_true: count as f64 - 0.5, slope: 1.0 }
    }

    /// How many corrected counts one nominal count of this cell spans.
    pub fn slope(&self) -> f64 {
        self.slope
    }

    /// The corrected position of nominal position `x`.
    pub fn to_true(&self, x: f64) -> f64 {
        let u = x - self.low_nominal;
        if u < 0.0 {
            self.low_true + u
        } else if u > 1.0 {
            self.low_true + self.slope + (u - 1.0)
        } else {
            self.low_true + u * self.slope
        }
    }

    /// The nominal position of corrected position `x` (the inverse of [`to_true`](Self::to_true)).
    pub fn to_nominal(&self, x: f64) -> f64 {
        let u = x - self.low_true;
        if u < 0.0 {
            self.low_nominal + u
        } else if u > self.slope {
            self.low_nominal + 1.0 + (u - self.slope)
        } else {
            self.low_nominal + u / self.slope
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_map_round_trips_and_hits_corrected_edges() {
        let mut c = Corrections::new(4).unwrap();
        c.set_edges(&[0.1, -0.2, 0.0, 0.3]).unwrap();
        let m = c.cell(5); // edges 5 (=1 mod 4) and 6 (=2 mod 4)
        assert!((m.to_true(4.5) - 4.3).abs() < 1e-12);
        assert!((m.to_true(5.5) - 5.5).abs() < 1e-12);
        for x in [3.0, 4.6, 5.0, 5.4, 7.0] {
            assert!((m.to_nominal(m.to_true(x)) - x).abs() < 1e-12);
        }
    }

    #[test]
    fn a_shift_beyond_the_limit_is_clamped_and_flagged() {
        use crate::{FitConfig, Flags, PositionEstimator, Sample, TimeStampEstimator, Transition};
        let mut c = Corrections::new(400).unwrap();
        assert_eq!(c.shift_limit(), 200.0, "half a revolution by default");
        c.set_torsion(1e6, 0.0).unwrap();
        let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(FitConfig::default()).unwrap();
        for k in 1..10i64 {
            est.push(Transition { t: 1000 * k as u64, count: k }).unwrap();
        }
        let sample = Sample::at_freeze(9500, 9);
        let big = Operating { command: 1.0, ..Operating::default() };
        let e = est.estimate_corrected(sample, &c, &big);
        assert!(e.quality.flags.contains(Flags::CORRECTION_CLAMPED));
        assert!((e.position - 9.5 - 200.0).abs() < 1.0, "{}", e.position);
        // Not finite: no shift at all, flagged.
        let nan = Operating { command: f64::NAN, ..Operating::default() };
        let e = est.estimate_corrected(sample, &c, &nan);
        assert!(e.quality.flags.contains(Flags::CORRECTION_CLAMPED));
        assert!(e.position.is_finite() && (e.position - 9.5).abs() < 1.0, "{}", e.position);
        // Within the bound: applied as is, no flag.
        c.set_shift_limit(1e7).unwrap();
        let e = est.estimate_corrected(sample, &c, &big);
        assert!(!e.quality.flags.contains(Flags::CORRECTION_CLAMPED));
        assert!(c.set_shift_limit(f64::NAN).is_err());
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Corrections::new(0).is_err());
        let mut c = Corrections::new(2).unwrap();
        assert!(c.set_edges(&[0.0]).is_err());
        assert!(c.set_edges(&[0.6, -0.6]).is_err());
        assert!(c.set_delay(f64::NAN).is_err());
    }

    #[test]
    fn corrected_stamps_give_the_reference_motion() {
        use crate::{FitConfig, PositionEstimator, Sample, TimeStampEstimator, Transition};
        // Edge e truly lies at e - 0.5 + err[e mod 4]; the shaft moves at 1 count per 1000 ticks.
        let err = [0.1, -0.1, 0.05, -0.05];
        let mut c = Corrections::new(4).unwrap();
        c.set_edges(&err).unwrap(); // added to the nominal position: the true offsets
        let mut plain: TimeStampEstimator<5> =
            TimeStampEstimator::new(FitConfig::default()).unwrap();
        let mut fixed = plain;
        let (mut worst_plain, mut worst_fixed) = (0.0f64, 0.0f64);
        for e in 1..40i64 {
            let x_true = e as f64 - 0.5 + err[e.rem_euclid(4) as usize];
            let t = 1_000_000 + (x_true * 1000.0) as u64;
            plain.push(Transition { t, count: e }).unwrap();
            fixed.push(Transition { t, count: e }).unwrap();
            let ts = t + 300;
            let truth = (ts - 1_000_000) as f64 / 1000.0;
            let s = Sample::at_freeze(ts, e);
            let a = plain.estimate(s);
            let b = fixed.estimate_corrected(s, &c, &Operating::default());
            if e > 5 {
                worst_plain = worst_plain.max((a.position - truth).abs());
                worst_fixed = worst_fixed.max((b.position - truth).abs());
            }
        }
        assert!(worst_fixed < 0.01, "corrected error {worst_fixed}");
        assert!(worst_plain > 0.05, "plain error {worst_plain}");
    }

    // Counts per thread, so the check below holds while other tests run.
    #[global_allocator]
    static GLOBAL: testkit::CountingAllocator = testkit::CountingAllocator;

    #[test]
    fn corrected_estimates_allocate_nothing() {
        use crate::{FitConfig, PositionEstimator, Sample, TimeStampEstimator, Transition};
        let mut c = Corrections::new(400).unwrap();
        let table: Vec<f64> = (0..400).map(|k| 0.05 * (k as f64 * 0.1).sin()).collect();
        c.set_edges(&table).unwrap();
        c.set_delay(1e-6).unwrap();
        c.set_torsion(2.0, 1e-4).unwrap();
        c.set_backlash(0.5).unwrap();
        let mut est: TimeStampEstimator<16> =
            TimeStampEstimator::new(FitConfig::default()).unwrap();
        let before = testkit::Tally::current().allocs;
        for k in 1..20_000i64 {
            est.push(Transition { t: 1000 * k as u64, count: k }).unwrap();
            let op =
                Operating { command: 0.3, acceleration: 10.0, side: 1.0, ..Operating::default() };
            let e = est.estimate_corrected(Sample::at_freeze(1000 * k as u64 + 500, k), &c, &op);
            assert!(e.position.is_finite());
        }
        assert_eq!(testkit::Tally::current().allocs, before, "estimate_corrected allocated");
    }
}
