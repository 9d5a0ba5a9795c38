//! The estimator this project is about: a polynomial through the last time stamps,
//! extrapolated to the freeze time, its order and window fixed or chosen each cycle.

mod fixed;
#[cfg(test)]
mod reference_checks;

use crate::cell_guard::{guard, LastEdge, RawPrediction};
use crate::cell_posterior::Spread;
use crate::history::MAX_STAMPS;
use crate::poly_fit::local_time;
use crate::selector::{Candidate, Selector};
use crate::taylor_bias::TaylorBias;
use crate::windows::Windows;
use crate::{
    CellMap, Corrections, Estimate, EstimatorError, FitConfig, Flags, Operating, PolyFit,
    PolyValue, PositionEstimator, Quality, Sample, Stamp, StampHistory, Transition,
};
use fixed::FixedWindow;

/// How many times its measured rms miss the guard allows a prediction to be off (rule 4
/// of the cell guard), at the newest interval's distance from the newest stamp.
const UNCERTAINTY_K: f64 = 2.0;
/// How many noise rms a higher order's prediction may differ by from noise alone.
pub(crate) const NOISE_K: f64 = 3.0;

/// What a cycle's estimate takes from the stamps alone: the same at every cycle until a
/// stamp comes (or the offsets change), when only the freeze time is new.
#[derive(Clone, Copy, Debug)]
struct Chosen {
    /// The position's fit, its residual set.
    fit: PolyFit,
    /// The velocity's, when another candidate than the position's.
    velocity_fit: Option<PolyFit>,
    /// The next higher order's (see [`next_order_fit`]).
    next: Option<PolyFit>,
    /// The position candidate's score, if any.
    score: Option<f64>,
    flags: Flags,
    /// Ticks from the second-newest stamp to the newest (0 with one stamp).
    interval: u64,
    /// The position candidate's Taylor bias.
    taylor: Option<TaylorBias>,
    /// The stamps it was chosen from: the history's generation and the newest stamp (with
    /// its offset; the windows keep the others' offsets).
    generation: u64,
    newest: Stamp,
}

/// Least-squares polynomial through the newest stamps of the last `N`, extrapolated to the
/// freeze time and kept within the current count's cell.
///
/// Fixed ([`FitConfig::fixed`]): order `m` through `n` stamps. Adaptive (the default
/// [`FitConfig`]): each new stamp scores every candidate order (1–3) and window (2–32) by
/// how far its fit through the older stamps missed the new one; the position comes from
/// the candidate with the least mean square miss, the velocity from the one with the
/// least estimated slope error (see the selector's notes in the crate's source). Work per
/// cycle is bounded (at most 36 candidates of at most 4 terms) and nothing allocates; a
/// cycle that brings no new stamp evaluates the fits chosen at the last one (the scoring and
/// the choice depend on the stamps alone), and a fixed setting has an update of its own
/// (one window, no candidates), both giving the general update's numbers to the last bit.
///
/// What it guarantees at every cycle: the position lies in the freeze count's cell (so it
/// is off by less than one count plus the distance the shaft moved within a stamp tick),
/// the speed is at most the cell's far edge over the time since the newest stamp. Fixed,
/// the position is the middle of what the prediction's measured uncertainty and the cell
/// leave possible; adaptive, it is the posterior mean of the position given the
/// prediction, with the standard deviation it estimates each cycle
/// ([`prediction_spread`](Self::prediction_spread)), and the count, held where its chance
/// of being more than 0.05 counts worse than the count is at most 0.1 % (see the crate's
/// source, `cell_posterior.rs`). So the position is never more than half a count worse than the count, at
/// reversals and at rest too; on trajectories that do not reverse between stamps, with
/// edges jittered by σ counts rms, its error stays below half a count plus 6σ: the
/// properties of `tests/suite/guard_guarantee.rs` check both on random noisy trajectories.
#[derive(Clone, Copy, Debug)]
pub struct TimeStampEstimator<const N: usize = MAX_STAMPS> {
    config: FitConfig,
    history: StampHistory<N>,
    pending: Flags,
    selector: Selector,
    /// This cycle's window sums and factors (scratch, refilled every estimate).
    windows: Windows,
    /// The standard deviation of the last position prediction, counts (adaptive).
    spread: f64,
    /// A fixed setting's window factors (its own update, `fixed.rs`).
    fixed: FixedWindow,
    /// The fits chosen at the last cycle, kept while the stamps stay the same.
    kept: Option<Chosen>,
    /// Tests only: run a fixed setting through the general update, the reference the
    /// fixed update is checked against.
    #[cfg(test)]
    general: bool,
}

impl<const N: usize> TimeStampEstimator<N> {
    /// A new estimator; an error if `config` is inconsistent or does not fit in `N`.
    pub fn new(config: FitConfig) -> Result<Self, EstimatorError> {
        config.validate(N)?;
        let window = config.stamps.min(N as u8);
        let selector = if config.adaptive {
            Selector::adaptive(config.order, window)
        } else {
            Selector::fixed(config.order, config.stamps)
        };
        Ok(TimeStampEstimator {
            config,
            history: StampHistory::new(config.mode),
            pending: Flags::NONE,
            selector,
            windows: Windows::new(),
            spread: 0.0,
            fixed: FixedWindow::new(),
            kept: None,
            #[cfg(test)]
            general: false,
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

    /// The estimated timing noise of the edges, counts rms: the residual variance of the
    /// highest order through the shortest window of 8 stamps or more (a fixed fit: its own,
    /// when it has 8 stamps or more), smoothed; 0 before it is known or for a shorter fixed fit.
    pub fn edge_noise(&self) -> f64 {
        self.selector.noise_rms()
    }

    /// The estimated standard deviation of the last estimate's prediction at the freeze,
    /// before the cell and the count were taken into account, counts (adaptive: the edge
    /// noise through the fit's leverage plus its estimated model error; 0 when fixed or
    /// before the first fit).
    pub fn prediction_spread(&self) -> f64 {
        self.spread
    }

    /// The `k`-th newest stamp with its offset set by `offset`.
    fn stamp(&self, k: usize, offset: &impl Fn(&Stamp) -> f64) -> Option<Stamp> {
        self.history.newest(k).map(|s| Stamp { offset: offset(s), ..*s })
    }

    /// Refills the windows: one pass over the newest stamps (one more than the largest
    /// window, for scoring).
    fn fill_windows(&mut self, newest: &Stamp, offset: &impl Fn(&Stamp) -> f64) {
        let depth = self.history.len().min(self.selector.max_stamps().min(N) + 1);
        // The highest order fitted (adaptive: at most 3), one more for the next-order check.
        let order = if self.config.adaptive { self.config.order.min(3) } else { self.config.order };
        let terms = usize::from(order) + 2;
        let slopes = self.config.adaptive;
        self.windows.fill(&self.history, newest, (depth, terms, slopes), offset);
    }

    /// The estimate from the stamps, before the pending flags and the count observation.
    fn estimate_stamps(
        &mut self,
        sample: &Sample,
        offset: &impl Fn(&Stamp) -> f64,
        cell: &CellMap,
    ) -> Estimate {
        #[cfg(test)]
        let fixed = !self.config.adaptive && !self.general;
        #[cfg(not(test))]
        let fixed = !self.config.adaptive;
        if fixed {
            return self.estimate_fixed(sample, offset, cell);
        }
        let Some(newest) = self.stamp(0, offset) else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        // Read in place: the fits are not copied out of `kept`.
        if !self.kept.as_ref().is_some_and(|k| self.still_holds(k, &newest, offset)) {
            if let Err(e) = self.choose_fits(&newest, offset) {
                self.kept = None;
                return Estimate::from_count(sample.count, e);
            }
        }
        let Some(Chosen { fit, velocity_fit, next, score, flags, interval, taylor, .. }) =
            &self.kept
        else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        let (score, flags, interval, taylor) = (*score, *flags, *interval, *taylor);
        let age = sample.t.saturating_sub(newest.t);
        // What noise explains is no error of the prediction: count only the rest.
        let noise = self.selector.noise_rms();
        // How far the freeze is past the newest stamp in the score's terms: the newest
        // interval's power of the order's next term (once for both uses).
        let reach =
            (interval > 0).then(|| (age as f64 / interval as f64).powi(i32::from(fit.order()) + 1));
        let missed = match (score, reach) {
            (Some(s), Some(reach)) => (s - noise * noise).max(0.0).sqrt() * reach,
            _ => 0.0,
        };
        let now = fit.eval(sample.t);
        let change = order_error_between(next.as_ref(), fit.order() + 1, now.x, sample.t);
        let truncation = (change - NOISE_K * noise).max(0.0);
        let uncertainty = UNCERTAINTY_K * missed.max(truncation);
        let spread = self.config.adaptive.then(|| {
            let misses = score.zip(reach);
            let trend = taylor.map(|b| (b, age as f64, fit.order()));
            Spread::new(noise, leverage(&mut self.windows, fit, sample.t), change, misses, trend)
        });
        self.spread = spread.map_or(0.0, |s| s.prediction);
        let mut e = self.estimate_from_fit_at(
            (fit, now),
            velocity_fit.as_ref(),
            sample,
            &newest,
            cell,
            (uncertainty, spread),
        );
        e.quality.flags |= flags;
        e
    }

    /// Whether `kept`, chosen at an earlier cycle, is what [`choose_fits`](Self::choose_fits)
    /// would choose now: the same stamps (the history unchanged since) with the same
    /// offsets. Then the windows' sums, factors and scores are the same too.
    fn still_holds(&self, kept: &Chosen, newest: &Stamp, offset: &impl Fn(&Stamp) -> f64) -> bool {
        #[cfg(test)]
        if self.general {
            return false;
        }
        kept.generation == self.history.generation()
            && kept.newest == *newest
            && self.windows.same_offsets(&self.history, offset)
    }

    /// Fills the windows, scores the candidates against a new stamp and chooses this
    /// cycle's fits, kept in `kept` (made there: no copy of the fits): everything of an
    /// estimate that depends on the stamps only; the flag of the count's estimate when there
    /// is no fit.
    fn choose_fits(
        &mut self,
        newest: &Stamp,
        offset: &impl Fn(&Stamp) -> f64,
    ) -> Result<(), Flags> {
        self.fill_windows(newest, offset);
        let depth = self.windows.depth();
        let interval = if depth >= 2 { self.windows.span(1) } else { 0 };
        if depth >= 2 {
            self.selector.score((newest.t, newest.count), &mut self.windows);
        }
        let available = depth.min(self.selector.max_stamps());
        let (order, n, score, mut flags, velocity) = self.choose(available);
        let Some(mut fit) = self.windows.fit(order, n) else {
            return Err(Flags::NO_STAMPS);
        };
        // A constant through edge positions is worse than the cell centre: when only order
        // 0 is possible but more was asked for, the count is the better answer.
        if fit.order() == 0 && self.config.order > 0 {
            return Err(Flags::REDUCED_ORDER);
        }
        if fit.order() < order {
            flags |= Flags::REDUCED_ORDER;
        }
        let velocity_fit = velocity
            .filter(|c| (c.order, usize::from(c.stamps)) != (fit.order(), n))
            .and_then(|c| self.windows.fit(c.order, usize::from(c.stamps)));
        self.windows.residual(&mut fit);
        let next = next_order_fit(&mut self.windows, &fit);
        let taylor = self.selector.taylor(fit.order(), usize::from(fit.stamps()));
        self.kept = Some(Chosen {
            fit,
            velocity_fit,
            next,
            score,
            flags,
            interval,
            taylor,
            generation: self.history.generation(),
            newest: *newest,
        });
        Ok(())
    }

    /// Order, window, its score (if any) and flags for this cycle, and the velocity's
    /// candidate (adaptive).
    fn choose(&self, available: usize) -> (u8, usize, Option<f64>, Flags, Option<Candidate>) {
        if !self.config.adaptive {
            let n = usize::from(self.config.stamps).min(available);
            let order = self.config.order.min(n.saturating_sub(1) as u8);
            let reduced = n < usize::from(self.config.stamps) || order < self.config.order;
            let score = (!reduced).then(|| self.selector.first_score()).flatten();
            let flags = if reduced { Flags::REDUCED_ORDER } else { Flags::NONE };
            return (order, n, score, flags, None);
        }
        let (position, velocity) = self.selector.best_both(available);
        match position {
            Some((c, s)) => (c.order, usize::from(c.stamps), Some(s), Flags::NONE, velocity),
            // Too few stamps scored yet: the thesis' order 2 through 3.
            None => {
                let n = available.min(3);
                let order = 2.min(n.saturating_sub(1) as u8);
                (order, n, None, Flags::REDUCED_ORDER, velocity)
            }
        }
    }

    /// The guarded estimate from `fit`, whose value at the freeze is `now` (velocity and
    /// acceleration from `velocity_fit` if given); `cell` maps the fit's (corrected)
    /// positions to the nominal ones the guard reasons in, and back.
    fn estimate_from_fit_at(
        &self,
        (fit, now): (&PolyFit, PolyValue),
        velocity_fit: Option<&PolyFit>,
        sample: &Sample,
        newest: &Stamp,
        cell: &CellMap,
        (uncertainty, spread): (f64, Option<Spread>),
    ) -> Estimate {
        let hz = self.config.clock_hz;
        let at = sample.t.saturating_add(sample.horizon);
        let ahead = if at == sample.t { now } else { fit.eval(at) };
        let motion = velocity_fit.map_or(ahead, |v| v.eval(at));
        let slope = cell.slope();
        let raw = RawPrediction {
            x: cell.to_nominal(now.x),
            x_ahead: cell.to_nominal(ahead.x),
            v_ahead: motion.dx * hz / slope,
            a_ahead: motion.ddx * hz * hz / slope,
            uncertainty: uncertainty / slope,
            spread: spread
                .map(|s| Spread { prediction: s.prediction / slope, edge: s.edge / slope }),
        };
        let last = LastEdge {
            t: newest.t,
            position: newest.nominal_position(),
            direction: newest.direction.sign(),
        };
        let g = guard(raw, sample, last, hz, |t| cell.to_nominal(fit.eval(t).x));
        Estimate {
            position: cell.to_true(g.x),
            velocity: g.v * slope,
            acceleration: g.a * slope,
            quality: Quality {
                residual: fit.residual(),
                stamps_used: fit.stamps(),
                order: fit.order(),
                age: sample.t.saturating_sub(newest.t),
                flags: g.flags,
            },
        }
    }

    /// The estimate for `sample` with `corrections` applied: each stamp's position gets the
    /// correction of its edge before the fit, the cell guard works on the corrected cell,
    /// and the estimate gets the dynamic correction for `operating` and moves ahead by the
    /// stamps' delay; the velocity gets those corrections' rate, and both the scale
    /// correction. Use a [`FitConfig::clock_hz`] from [`Corrections::clock_hz`] to
    /// correct clock drift. Allocation-free, like [`PositionEstimator::estimate`].
    pub fn estimate_corrected(
        &mut self,
        sample: Sample,
        corrections: &Corrections,
        operating: &Operating,
    ) -> Estimate {
        let cell = corrections.cell(sample.count);
        let mut e = self.estimate_with(&sample, &|s: &Stamp| corrections.stamp(s), &cell);
        let (shift, clamped) = corrections.shift(operating, e.velocity);
        let scale = corrections.scale();
        e.position += shift + scale * e.position;
        let rate = corrections.dynamic_rate(operating);
        // A rate that is not finite (a bad operating input) moves nothing, like the shift.
        e.velocity = e.velocity * (1.0 + scale) + if rate.is_finite() { rate } else { 0.0 };
        if clamped {
            e.quality.flags |= Flags::CORRECTION_CLAMPED;
        }
        e
    }

    fn estimate_with(
        &mut self,
        sample: &Sample,
        offset: &impl Fn(&Stamp) -> f64,
        cell: &CellMap,
    ) -> Estimate {
        let pending = core::mem::take(&mut self.pending);
        let mut estimate = self.estimate_stamps(sample, offset, cell);
        if estimate.quality.age == u64::MAX {
            estimate.position = cell.to_true(estimate.position);
        }
        estimate.quality.flags |= pending;
        self.history.observe_count(sample.t, sample.count);
        estimate
    }
}

/// The fit of the next higher order through the same window as `fit`, or one stamp more
/// where the window holds no more than the order needs (`None` where the windows cannot
/// make it). How much it moves the prediction ([`order_error_between`]) is the embedded
/// estimate of the error of truncating the motion at `fit`'s order, as in Richardson
/// extrapolation: a quadratic trajectory gives 0 for order 2; a ripple turning faster
/// than the window can see gives the size of what the order misses.
fn next_order_fit(windows: &mut Windows, fit: &PolyFit) -> Option<PolyFit> {
    let order = fit.order() + 1;
    let n = usize::from(fit.stamps()).max(usize::from(order) + 1);
    if order > crate::MAX_ORDER || n > windows.depth() {
        return None;
    }
    windows.fit(order, n)
}

/// `|higher(t) − value|` when `higher` has the order `order` (0 otherwise): how far the
/// next order moves the prediction `value` at `t`.
fn order_error_between(higher: Option<&PolyFit>, order: u8, value: f64, t: u64) -> f64 {
    match higher {
        Some(higher) if higher.order() == order => (higher.eval(t).x - value).abs(),
        _ => 0.0,
    }
}

/// The variance factor of `fit`'s value at `t` (its leverage there), and that of one order
/// more through the same window (0 when the window is not factored that far, which the
/// spread takes as no extra variance, like `None`: it counts only `h1 - h > 0`).
fn leverage(windows: &mut Windows, fit: &PolyFit, t: u64) -> (f64, Option<f64>) {
    let order = usize::from(fit.order());
    let Some((f, scale)) = windows.factor(usize::from(fit.stamps())) else {
        return (0.0, None);
    };
    let h = f.value_variance_factors(local_time(t, fit.t_newest(), scale));
    (h[order], h.get(order + 1).copied())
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
        self.estimate_with(&sample, &|_: &Stamp| 0.0, &CellMap::identity(sample.count))
    }

    fn reset(&mut self) {
        self.history.clear();
        self.pending = Flags::NONE;
        self.selector.reset();
        self.windows.forget();
        self.fixed.forget();
        self.kept = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell_posterior::soft_cell_mean;
    use crate::Direction;

    #[test]
    fn in_a_wider_corrected_cell_the_posterior_is_that_of_the_corrected_counts() {
        // Count 6's cell is 1.5 counts wide after the corrections ([5.25, 6.75]). A line
        // through the stamps' corrected positions, 4.5 at tick 8000 and 5.25 at 10,000,
        // predicts 6.68 at tick 13,813 (3813 ticks on), 0.07 inside the far edge; with a
        // prediction spread and an edge noise of 0.06 corrected counts each, the position
        // is the posterior mean in the corrected cell, moved inward by the edge. The guard
        // reasons in nominal counts (the spread divided by the cell's width); mapped back,
        // the same mean.
        let mut corrections = Corrections::new(4).unwrap();
        corrections.set_edges(&[0.0, 0.0, -0.25, 0.25]).unwrap();
        let cell = corrections.cell(6);
        assert_eq!(cell.slope(), 1.5);
        let stamp = |t: u64, count: i64| {
            let s = Stamp { t, count, direction: Direction::Up, guessed: false, offset: 0.0 };
            Stamp { offset: corrections.stamp(&s), ..s }
        };
        let (newest, older) = (stamp(10_000, 6), stamp(8000, 5));
        assert_eq!((newest.position(), older.position()), (5.25, 4.5));
        let fit = PolyFit::fit(&[newest, older], 1).unwrap();
        let est: TimeStampEstimator = TimeStampEstimator::new(FitConfig::default()).unwrap();
        let sample = Sample::at_freeze(13_813, 6);
        let a = fit.eval(sample.t).x;
        let spread = Spread { prediction: 0.06, edge: 0.06 };
        let now = fit.eval(sample.t);
        let e = est.estimate_from_fit_at(
            (&fit, now),
            None,
            &sample,
            &newest,
            &cell,
            (0.0, Some(spread)),
        );
        let want = soft_cell_mean(a, spread, 5.25, 6.75);
        assert!((a - 6.68).abs() < 1e-3, "prediction {a}");
        assert!(a - want > 0.01, "the edge moves the posterior inward: {want} from {a}");
        assert!((e.position - want).abs() < 1e-9, "{} (want {want})", e.position);
    }
}
