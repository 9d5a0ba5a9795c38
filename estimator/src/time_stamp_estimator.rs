//! The estimator this project is about: a polynomial through the last time stamps,
//! extrapolated to the freeze time.

use crate::cell_guard::{guard, LastEdge, RawPrediction};
use crate::history::MAX_STAMPS;
use crate::{
    CellMap, Corrections, Estimate, EstimatorError, FitConfig, Flags, Operating, PolyFit,
    PositionEstimator, Quality, Sample, Stamp, StampHistory, Transition,
};

/// Least-squares polynomial of order `m` through the newest `n` of the last `N` stamps,
/// extrapolated to the freeze time and kept within the current count's cell.
#[derive(Clone, Copy, Debug)]
pub struct TimeStampEstimator<const N: usize = MAX_STAMPS> {
    config: FitConfig,
    history: StampHistory<N>,
    pending: Flags,
}

impl<const N: usize> TimeStampEstimator<N> {
    /// A new estimator; an error if `config` is inconsistent or does not fit in `N`.
    pub fn new(config: FitConfig) -> Result<Self, EstimatorError> {
        config.validate(N)?;
        Ok(TimeStampEstimator {
            config,
            history: StampHistory::new(config.mode),
            pending: Flags::NONE,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FitConfig {
        &self.config
    }

    /// The stamps held.
    pub fn history(&self) -> &StampHistory<N> {
        &self.history
    }

    /// The newest `n` stamps, newest first, copied into a fixed array.
    fn window(&self) -> ([Stamp; MAX_STAMPS], usize) {
        let mut out = [Stamp::default(); MAX_STAMPS];
        let n = usize::from(self.config.stamps).min(self.history.len());
        for (k, slot) in out.iter_mut().enumerate().take(n) {
            if let Some(s) = self.history.newest(k) {
                *slot = *s;
            }
        }
        (out, n)
    }

    /// The highest order up to the configured one that the window supports.
    fn fit_window(&self, window: &[Stamp]) -> Option<PolyFit> {
        let highest = self.config.order.min(window.len().saturating_sub(1) as u8);
        (0..=highest)
            .rev()
            .find_map(|order| PolyFit::fit(window, order))
    }

    /// The guarded estimate from `fit`; `cell` maps the fit's (corrected) positions to the
    /// nominal ones the guard reasons in, and back.
    fn estimate_from_fit(
        &self,
        fit: &PolyFit,
        sample: &Sample,
        newest: &Stamp,
        cell: &CellMap,
    ) -> Estimate {
        let hz = self.config.clock_hz;
        let now = fit.eval(sample.t);
        let ahead = fit.eval(sample.t.saturating_add(sample.horizon));
        let slope = cell.slope();
        let raw = RawPrediction {
            x: cell.to_nominal(now.x),
            x_ahead: cell.to_nominal(ahead.x),
            v_ahead: ahead.dx * hz / slope,
            a_ahead: ahead.ddx * hz * hz / slope,
        };
        let age = sample.t.saturating_sub(newest.t);
        let last = LastEdge {
            t: newest.t,
            position: newest.nominal_position(),
            direction: newest.direction.sign(),
        };
        let g = guard(raw, sample, last, hz, |t| cell.to_nominal(fit.eval(t).x));
        let mut flags = g.flags;
        if fit.order() < self.config.order || fit.stamps() < self.config.stamps {
            flags |= Flags::REDUCED_ORDER;
        }
        Estimate {
            position: cell.to_true(g.x),
            velocity: g.v * slope,
            acceleration: g.a * slope,
            quality: Quality {
                residual: fit.residual(),
                stamps_used: fit.stamps(),
                order: fit.order(),
                age,
                flags,
            },
        }
    }
}

impl<const N: usize> TimeStampEstimator<N> {
    /// The estimate for `sample` with `corrections` applied: each stamp's position gets the
    /// correction of its edge before the fit, the cell guard works on the corrected cell,
    /// and the estimate gets the dynamic correction for `operating` and moves ahead by the
    /// stamps' delay. Use a [`FitConfig::clock_hz`] from [`Corrections::clock_hz`] to
    /// correct clock drift. Allocation-free, like [`PositionEstimator::estimate`].
    pub fn estimate_corrected(
        &mut self,
        sample: Sample,
        corrections: &Corrections,
        operating: &Operating,
    ) -> Estimate {
        let (mut window, n) = self.window();
        for s in window.iter_mut().take(n) {
            s.offset = corrections.stamp(s);
        }
        let cell = corrections.cell(sample.count);
        let mut e = self.estimate_window(&sample, &window[..n], &cell);
        let (shift, clamped) = corrections.shift(operating, e.velocity);
        e.position += shift;
        if clamped {
            e.quality.flags |= Flags::CORRECTION_CLAMPED;
        }
        e
    }

    fn estimate_window(&mut self, sample: &Sample, window: &[Stamp], cell: &CellMap) -> Estimate {
        let pending = core::mem::take(&mut self.pending);
        let fit = self.fit_window(window);
        let mut estimate = match (fit, window.first()) {
            // A constant through edge positions is worse than the cell centre: when only
            // order 0 is possible but more was asked for, the count is the better answer.
            (Some(fit), _) if fit.order() == 0 && self.config.order > 0 => {
                Estimate::from_count(sample.count, Flags::REDUCED_ORDER)
            }
            (Some(fit), Some(newest)) => self.estimate_from_fit(&fit, sample, newest, cell),
            _ => Estimate::from_count(sample.count, Flags::NO_STAMPS),
        };
        if estimate.quality.age == u64::MAX {
            estimate.position = cell.to_true(estimate.position);
        }
        estimate.quality.flags |= pending;
        self.history.observe_count(sample.t, sample.count);
        estimate
    }
}

impl<const N: usize> PositionEstimator for TimeStampEstimator<N> {
    fn name(&self) -> &'static str {
        "fit"
    }

    fn push(&mut self, transition: Transition) -> Result<(), EstimatorError> {
        let outcome = self.history.push(transition)?;
        if outcome.lost > 0 {
            self.pending |= Flags::LOST_TRANSITIONS;
        }
        if outcome.guessed {
            self.pending |= Flags::DIRECTION_GUESSED;
        }
        Ok(())
    }

    fn estimate(&mut self, sample: Sample) -> Estimate {
        let (window, n) = self.window();
        self.estimate_window(&sample, &window[..n], &CellMap::identity(sample.count))
    }

    fn reset(&mut self) {
        self.history.clear();
        self.pending = Flags::NONE;
    }
}
