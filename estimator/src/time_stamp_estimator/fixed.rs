//! The fixed setting's update: one window, factored once a cycle, and no candidates.
//!
//! The general update (the adaptive one's) keeps the power sums of every prefix of the
//! history, a cache of factors per window and a scored candidate set. A fixed setting
//! uses one window, the next order's check (through the same window, or one stamp more)
//! and, for its score, the window's fit made at the previous stamp: here one pass over
//! the window and one stamp more gives the two sums those need, one factorization serves
//! the fit, the next order and the next stamp's score, and each evaluation is made once.
//! Every number is the general update's, operation for operation (the same sums in the
//! same base time scale, the same factorization and evaluations): `reference_checks.rs` checks it
//! on random histories.

use super::{order_error_between, TimeStampEstimator, NOISE_K, UNCERTAINTY_K};
use crate::history::MAX_STAMPS;
use crate::moments::{Factor, Moments};
use crate::poly_fit::local_time;
use crate::taylor_bias::TaylorBias;
use crate::{CellMap, Estimate, Flags, PolyFit, Sample, Stamp};

/// The fixed window's factor at the newest stamp and the one made at the stamp before.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FixedWindow {
    /// `made[b]`: the factor of the window of `stamps` stamps, its time scale, and the
    /// newest stamp it was made at (`None`: none made since the last reset).
    made: [(Factor, f64, Option<Stamp>, usize); 2],
    /// The buffer of the newest stamp (the other holds the previous one's).
    cur: usize,
    /// This cycle's `(local time, position relative to the newest)` of the window's
    /// stamps, in the base time scale (the residual's points; scratch).
    points: [(f64, f64); MAX_STAMPS + 1],
}

impl FixedWindow {
    pub const fn new() -> FixedWindow {
        FixedWindow {
            made: [(Factor::EMPTY, 1.0, None, 0); 2],
            cur: 0,
            points: [(0.0, 0.0); MAX_STAMPS + 1],
        }
    }

    /// Forgets both factors (after the history was cleared).
    pub fn forget(&mut self) {
        self.made[0].2 = None;
        self.made[1].2 = None;
    }
}

/// The sums of one cycle: the window's and those of one stamp more.
struct Pass {
    /// The newest `n` stamps' and the newest `n + 1` stamps' sums (the second only when
    /// the depth holds them), in the time scale `base` (as the general update's
    /// `Windows::moments`: every window in the base scale).
    window: Moments,
    wider: Option<Moments>,
    base: f64,
    /// Ticks from the second-newest stamp to the newest (0 with one stamp).
    interval: u64,
}

impl Pass {
    /// The sums of the newest `n` stamps and their time scale.
    fn window(&self) -> (Moments, f64) {
        (self.window, self.base)
    }

    /// The same for the newest `n + 1` stamps, if the depth holds them.
    fn wider(&self) -> Option<(Moments, f64)> {
        self.wider.map(|m| (m, self.base))
    }
}

impl<const N: usize> TimeStampEstimator<N> {
    /// One pass over the newest `depth` stamps: the sums of the newest `n` and `n + 1`,
    /// and the window's points for its residual.
    fn fixed_pass(
        &mut self,
        newest: &Stamp,
        depth: usize,
        n: usize,
        offset: &impl Fn(&Stamp) -> f64,
    ) -> Pass {
        let span_to = |k: usize| self.history.newest(k).map_or(0, |s| newest.t.saturating_sub(s.t));
        let base = span_to(depth.saturating_sub(1)).max(1) as f64;
        let mut pass = Pass { window: Moments::default(), wider: None, base, interval: 0 };
        let mut m = Moments::default();
        for k in 0..depth.min(n + 1) {
            let Some(s) = self.history.newest(k) else {
                break;
            };
            let s = Stamp { offset: offset(s), ..*s };
            let y = s.position_from(newest);
            if k == 1 {
                pass.interval = newest.t.saturating_sub(s.t);
            }
            let u = local_time(s.t, newest.t, base);
            m.add(u, y);
            if k < n {
                // The residual's local times are the fit's, in the base scale.
                self.fixed.points[k] = (u, y);
            }
            if k + 1 == n {
                pass.window = m;
            } else if k == n {
                pass.wider = Some(m);
            }
        }
        pass
    }

    /// The estimate of a fixed setting (see the module's notes).
    pub(super) fn estimate_fixed(
        &mut self,
        sample: &Sample,
        offset: &impl Fn(&Stamp) -> f64,
        cell: &CellMap,
    ) -> Estimate {
        let Some(newest) = self.stamp(0, offset) else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        let stamps = usize::from(self.config.stamps);
        // As the general update: the window and one stamp more, for the score and the next order.
        let depth = self.history.len().min(stamps.min(N) + 1).min(MAX_STAMPS + 1);
        let n = stamps.min(depth);
        let order = self.config.order.min(n.saturating_sub(1) as u8);
        let reduced = n < stamps || order < self.config.order;
        let terms = usize::from(self.config.order) + 2;
        let pass = self.fixed_pass(&newest, depth, n, offset);
        // The window's factor, made once: the fit, the next order, the next stamp's score.
        let key = |s: &Stamp| (s.t, s.count);
        if self.fixed.made[self.fixed.cur].2.as_ref().map(key) != Some(key(&newest)) {
            self.fixed.cur ^= 1;
        }
        let (cur, prev) = (self.fixed.cur, self.fixed.cur ^ 1);
        let (window, scale) = pass.window();
        {
            let made = &mut self.fixed.made[cur];
            made.0.refactor(&window, terms.min(n));
            (made.1, made.2, made.3) = (scale, Some(newest), n);
        }
        if depth >= 2 && self.selector.begin_scoring(key(&newest)) {
            self.score_fixed(&newest, &pass, (depth, prev));
        }
        let mut flags = if reduced { Flags::REDUCED_ORDER } else { Flags::NONE };
        let score = (!reduced).then(|| self.selector.first_score()).flatten();
        let factor = &self.fixed.made[cur].0;
        let Some(mut fit) = (0..=order)
            .rev()
            .find_map(|o| factor.solve(o).map(|c| PolyFit::from_coeffs(c.c, o, n, &newest, scale)))
        else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        if fit.order() == 0 && self.config.order > 0 {
            return Estimate::from_count(sample.count, Flags::REDUCED_ORDER);
        }
        if fit.order() < order {
            flags |= Flags::REDUCED_ORDER;
        }
        fit.rms_residual_local(self.fixed.points[..n].iter().copied());
        let age = sample.t.saturating_sub(newest.t);
        let noise = self.selector.noise_rms();
        let missed = match score {
            Some(s) if pass.interval > 0 => {
                let reach = (age as f64 / pass.interval as f64).powi(i32::from(fit.order()) + 1);
                (s - noise * noise).max(0.0).sqrt() * reach
            }
            _ => 0.0,
        };
        let now = fit.eval(sample.t);
        let change = self.fixed_order_error(&fit, &pass, (depth, terms, now.x), &newest, sample.t);
        let truncation = (change - NOISE_K * noise).max(0.0);
        let uncertainty = UNCERTAINTY_K * missed.max(truncation);
        self.spread = 0.0;
        let mut e = self.estimate_from_fit_at(
            (&fit, now),
            None,
            sample,
            &newest,
            cell,
            (uncertainty, None),
        );
        e.quality.flags |= flags;
        e
    }

    /// The general update's `order_error` for the fixed fit: one order more through the
    /// same window, or through one stamp more where the window holds no more than the
    /// order needs.
    fn fixed_order_error(
        &self,
        fit: &PolyFit,
        pass: &Pass,
        (depth, terms, value): (usize, usize, f64),
        newest: &Stamp,
        t: u64,
    ) -> f64 {
        let order = fit.order() + 1;
        let n = usize::from(fit.stamps()).max(usize::from(order) + 1);
        if order > crate::MAX_ORDER || n > depth {
            return 0.0;
        }
        let higher = if n == usize::from(fit.stamps()) {
            let (f, scale, ..) = &self.fixed.made[self.fixed.cur];
            f.solve(order).map(|c| PolyFit::from_coeffs(c.c, order, n, newest, *scale))
        } else {
            // One stamp more: its own sums.
            let Some((m, scale)) = pass.wider() else {
                return 0.0;
            };
            let mut f = Factor::EMPTY;
            f.refactor(&m, terms.min(n));
            (0..=order)
                .rev()
                .find_map(|o| f.solve(o).map(|c| PolyFit::from_coeffs(c.c, o, n, newest, scale)))
        };
        order_error_between(higher.as_ref(), order, value, t)
    }

    /// Scores the fixed candidate against the newest stamp, as the general selector does:
    /// the window's fit made at the previous stamp when that is the second-newest now,
    /// else the fit through the stamps before the newest, made now.
    fn score_fixed(&mut self, newest: &Stamp, pass: &Pass, (depth, prev): (usize, usize)) {
        let n = usize::from(self.config.stamps);
        let o = usize::from(self.config.order);
        let w = (n + 1).min(depth);
        if !(w >= o + 2 && (w > n || n >= crate::selector::PROXY_FROM)) {
            return;
        }
        let previous = self.history.newest(1).map(|s| (s.t, s.count));
        let (f, scale, at, made_n) = &self.fixed.made[prev];
        let prior = at.filter(|p| Some((p.t, p.count)) == previous && *made_n == n);
        let mut older: Option<Factor> = None;
        let (factor, u, target, fitted) = match prior {
            Some(p) => (f, local_time(newest.t, p.t, *scale), newest.position_from(&p), n),
            None => {
                let m = if w > n {
                    match pass.wider() {
                        Some((m, _)) => m,
                        None => return,
                    }
                } else {
                    pass.window().0
                };
                let older = older.insert(Factor::EMPTY);
                older.refactor(&m.without_newest(), o + 1);
                (&*older, 0.0, 0.0, w - 1)
            }
        };
        // Only the fit's own order is scored.
        let mut value = None;
        factor.each_value_at(u, o, |i, v, rss| {
            if i == o {
                value = Some((v, rss));
            }
        });
        let power = TaylorBias::interval_power(pass.interval as f64, self.config.order);
        let mut noise = None;
        if let Some(value) = value {
            self.selector.record_first(value, (target, fitted, power), &mut noise);
        }
        self.selector.add_noise_sample(noise);
    }
}
