//! Choosing the fit each cycle: every candidate order and window is scored by how well it
//! foresaw the newest stamp, and the best one for position (and, separately, for
//! velocity) is used.
//!
//! Why this criterion: what the servo loop needs is an *extrapolation*, from the newest
//! stamp to the freeze, at most about one transition interval ahead. Each new stamp is a
//! free, exact test of exactly that: the fit of each candidate through the stamps before it,
//! extrapolated over the last interval, either lands on the new stamp or misses it. The
//! exponentially weighted mean square miss (a prequential, one-step-ahead prediction error,
//! the predictive form of cross-validation) measures bias and noise together, in counts,
//! with no model of the trajectory: a long window wins when edge noise dominates (it
//! averages), a short high-order one when the motion curves (it follows), and the choice
//! moves with speed, ripple and noise as they change. Merry et al. (2010) extend the
//! observation interval for the same reason (longer baselines cut the noise of velocity by
//! 54 % on their set-up), and the seed thesis finds that the best window depends on speed
//! and disturbance frequency: here the stamps themselves decide.
//!
//! Velocity is chosen by the estimated mean square error of the slope at the newest stamp:
//! its variance (the edge noise times the fit's variance factor) plus its square bias. The
//! bias is the embedded truncation-error estimate of Richardson extrapolation: how far the
//! next higher order through the same window moves the slope. For nested least-squares
//! fits the variance of that difference is exactly the difference of the two variances,
//! so subtracting it leaves an unbiased estimate of the square bias (a Mallows-Cp-like
//! risk estimate), smoothed over about thirty stamps. Unlike a one-step position miss it
//! sees the slope's own bias, which grows with the window much faster than the position's.
//!
//! The edge noise is the residual variance of one candidate, the highest order through the
//! shortest window of eight stamps or more, smoothed over about twenty stamps. Its residual
//! variance is an unbiased estimate of the noise variance wherever the order follows the
//! motion through the window, and of the windows that long it has the least bias where the
//! motion curves. The least residual variance over all such candidates, used before, was
//! the minimum of many estimates and so biased low: 0.79-0.85 of the true noise on every
//! noisy row of the study, which made the prediction's spread too small by as much and the
//! position's promise fail at 3-5 spreads (docs/thesis-study.md).

use crate::moments::Factor;
use crate::taylor_bias::TaylorBias;
use crate::windows::Windows;

/// The most windows a selector holds (the ladder's).
const SLOTS: usize = LADDER.len();
/// The windows an adaptive estimator tries (those from `order + 1` up to its largest).
const LADDER: [u8; 13] = [2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 20, 24, 32];
/// Weight of the newest miss in a score (and in its Taylor bias): a memory of about ten
/// stamps.
pub(crate) const SCORE_GAIN: f64 = 0.1;
/// Weight of the newest sample of a slope's square bias: a memory of about thirty stamps.
/// Measured on the study's rows: 0.1 left velocity 20-28 % above the best fixed setting
/// on the rippled cruise, 0.05 up to 12 %, 0.03 up to 8 % (docs/thesis-study.md).
const VBIAS_GAIN: f64 = 0.03;
/// Weight of the newest noise sample: a memory of about twenty stamps.
const NOISE_GAIN: f64 = 0.05;
/// The least fitted stamps of the candidate whose residual estimates the edge noise (the
/// highest order through the shortest such window).
const NOISE_WINDOW: usize = 8;
/// Windows from this long on are scored through one stamp less when the history holds no
/// stamp more.
pub(crate) const PROXY_FROM: usize = 12;

/// One fit setting: an order through a window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Candidate {
    pub order: u8,
    pub stamps: u8,
}

/// One window and the orders of its candidates.
#[derive(Clone, Copy, Debug, Default)]
struct Slot {
    stamps: u8,
    /// The candidates' orders: `lo..end`, a range (every order from 1 up to what the
    /// window holds, or a fixed setting's one).
    lo: u8,
    end: u8,
    /// The orders whose slope is scored, `lo..vend`: those whose next order fits in the
    /// window.
    vend: u8,
}

/// A scored set of candidates, as a structure of arrays: every score is indexed
/// `[order][slot]` (the slots' windows ascending), so that the candidates of one window are
/// a short run of orders with constant indices and the choice's loop runs over one order's
/// windows. A candidate that does not exist keeps every score `NaN`, like one not scored
/// yet, and so is never chosen.
///
/// The candidates' order, ties broken by it, is orders ascending, within an order windows
/// ascending (the order in which [`adaptive`](Self::adaptive) lists them).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Selector {
    slots: [Slot; SLOTS],
    len: usize,
    /// Mean square one-interval miss, counts² (`NaN` before the first).
    score: [[f64; SLOTS]; ORDERS],
    /// The misses as the next Taylor term of the newest intervals.
    taylor: [[TaylorBias; SLOTS]; ORDERS],
    /// Estimated mean square velocity error, (counts/tick)² (`NaN` before the first).
    vscore: [[f64; SLOTS]; ORDERS],
    /// Estimated square bias of the slope, (counts/tick)² (`NaN` before the first).
    vbias: [[f64; SLOTS]; ORDERS],
    /// The largest window.
    max_stamps: usize,
    /// The orders of all candidates: `orders.0..orders.1`.
    orders: (u8, u8),
    /// The first candidate's `(order, slot)`.
    first: Option<(u8, u8)>,
    /// Estimated variance of a stamp's position, counts² (`NaN` before the first).
    noise: f64,
    /// The newest stamp last scored against: (time, count).
    scored: Option<(u64, i64)>,
    /// Whether the velocity is chosen too (an adaptive selector).
    adaptive: bool,
    /// Scratch: the fit through the stamps before the newest where no prior one is at hand
    /// (the shortest window's every stamp: it has no velocity score, so it was not factored
    /// at the previous stamp). Kept, not made afresh: refactoring overwrites every term it
    /// reads.
    older: Factor,
}

/// Orders a candidate can have, 0 to [`MAX_ORDER`](crate::MAX_ORDER).
const ORDERS: usize = crate::MAX_ORDER as usize + 1;

impl Selector {
    /// The one fixed setting `order` through `stamps`.
    pub fn fixed(order: u8, stamps: u8) -> Selector {
        let mut s = Selector::empty();
        let order = order.min(crate::MAX_ORDER);
        s.push_slot(stamps, order, order + 1);
        s
    }

    /// Every order from 1 to `max_order` (at most 3) with every window of the ladder up to
    /// `max_stamps`.
    pub fn adaptive(max_order: u8, max_stamps: u8) -> Selector {
        let mut s = Selector::empty();
        s.adaptive = true;
        for &n in LADDER.iter().filter(|&&n| n <= max_stamps) {
            // The orders the window holds with a stamp to spare: those below `n`.
            s.push_slot(n, 1, (max_order.min(3) + 1).min(n));
        }
        s
    }

    /// Adds the window of `stamps` with the orders `lo..end` (none if empty).
    fn push_slot(&mut self, stamps: u8, lo: u8, end: u8) {
        if end <= lo || self.len >= SLOTS {
            return;
        }
        // Scored where the next order fits in the window.
        let vend = end.min(ORDERS as u8 - 1).min(stamps.saturating_sub(1)).max(lo);
        self.slots[self.len] = Slot { stamps, lo, end, vend };
        self.len += 1;
        self.max_stamps = self.max_stamps.max(usize::from(stamps));
        self.orders = (self.orders.0.min(lo), self.orders.1.max(end));
        if self.first.is_none_or(|(o, _)| lo < o) {
            self.first = Some((lo, (self.len - 1) as u8));
        }
    }

    fn empty() -> Selector {
        Selector {
            slots: [Slot::default(); SLOTS],
            len: 0,
            score: [[f64::NAN; SLOTS]; ORDERS],
            taylor: [[TaylorBias::default(); SLOTS]; ORDERS],
            vscore: [[f64::NAN; SLOTS]; ORDERS],
            vbias: [[f64::NAN; SLOTS]; ORDERS],
            max_stamps: 1,
            orders: (u8::MAX, 0),
            first: None,
            noise: f64::NAN,
            scored: None,
            adaptive: false,
            older: Factor::EMPTY,
        }
    }

    /// Forgets every score.
    pub fn reset(&mut self) {
        self.score = [[f64::NAN; SLOTS]; ORDERS];
        self.taylor = [[TaylorBias::default(); SLOTS]; ORDERS];
        self.vscore = [[f64::NAN; SLOTS]; ORDERS];
        self.vbias = [[f64::NAN; SLOTS]; ORDERS];
        self.noise = f64::NAN;
        self.scored = None;
    }

    /// The largest window any candidate uses.
    pub fn max_stamps(&self) -> usize {
        self.max_stamps
    }

    /// Estimated edge noise, counts rms (0 before it is known).
    pub fn noise_rms(&self) -> f64 {
        if self.noise.is_nan() {
            0.0
        } else {
            self.noise.sqrt()
        }
    }

    /// Scores every candidate against the newest stamp `(t, count)` once: the fit of its
    /// window through the stamps before the newest, extrapolated to it, and (adaptive) the
    /// slope of its window through the newest. Each window is factored once for all the
    /// orders that use it; the fits through the older stamps are those made at the
    /// previous stamp when one stamp came since (the study's and the bench's usual case),
    /// so then only the windows through the newest stamp are factored.
    pub fn score(&mut self, newest: (u64, i64), windows: &mut Windows) {
        if !self.begin_scoring(newest) {
            return;
        }
        // The edge noise's sample this stamp: (stamps fitted, order, residual variance) of
        // the highest order through the shortest window of at least NOISE_WINDOW stamps.
        let mut noise_sample: Option<NoiseSample> = None;
        let depth = windows.depth();
        // The newest interval: how far each candidate extrapolated to the newest stamp.
        let interval = if depth >= 2 { windows.span(1) as f64 } else { 0.0 };
        // The Taylor bias' power of that interval, per order (the same for every window),
        // where it can take a miss.
        let powers: [Option<f64>; ORDERS] = core::array::from_fn(|o| {
            Some(TaylorBias::interval_power(interval, o as u8)).filter(|&p| TaylorBias::usable(p))
        });
        for k in 0..self.len {
            let slot = self.slots[k];
            // The window with the new stamp; a long one the history cannot hold with one
            // stamp more is tested through one stamp less (the longest windows differ
            // little, and without this the 16-stamp fit, the best one under heavy edge
            // noise, would never be chosen).
            let n = usize::from(slot.stamps);
            let w = (n + 1).min(depth);
            if !(w > n || n >= PROXY_FROM) {
                continue;
            }
            // The orders with a stamp to spare beyond their terms: `lo..top_end`.
            let lo = usize::from(slot.lo);
            let top_end = usize::from(slot.end).min(w.saturating_sub(1));
            if top_end <= lo {
                continue;
            }
            let top = top_end - 1;
            // Every order's prediction of the newest stamp and residual at once: from the
            // window's factor made at the previous stamp when it is at hand (one stamp
            // came since), else from the older stamps' sums, factored now.
            let (factor, u, target, fitted) = match windows.prior(n) {
                Some((prior, u, y)) => (prior, u, y, n),
                None => {
                    let (m, _) = windows.moments(w);
                    self.older.refactor(&m.without_newest(), top + 1);
                    // In the newest stamp's frame: it is at u = 0, y = 0.
                    (&self.older, 0.0, 0.0, w - 1)
                }
            };
            // The highest order with a value whose residual samples the noise.
            let mut noisiest = None;
            let (score, taylor) = (&mut self.score, &mut self.taylor);
            factor.each_value_at(u, top, |o, predicted, rss| {
                if o < lo || o >= top_end {
                    return;
                }
                record_miss((&mut score[o][k], &mut taylor[o][k]), predicted - target, powers[o]);
                if noise_eligible(fitted, o) {
                    noisiest = Some((o as u8, rss));
                }
            });
            offer_noise(&mut noise_sample, fitted, noisiest);
        }
        self.add_noise_sample(noise_sample);
        let noise = if self.noise.is_nan() { 0.0 } else { self.noise };
        // A fixed setting never asks for its velocity score.
        if self.adaptive {
            self.score_velocity(windows, noise);
        }
    }

    /// Marks the newest stamp `(t, count)` scored; `false` if it was already (each stamp
    /// is scored once, however many estimates see it).
    pub fn begin_scoring(&mut self, newest: (u64, i64)) -> bool {
        if self.scored == Some(newest) {
            return false;
        }
        self.scored = Some(newest);
        true
    }

    /// Records the first candidate's (a fixed setting's one) prediction `(predicted, rss)`
    /// of the newest stamp, through `fitted` stamps, against the stamp's position `target`,
    /// with the Taylor bias' interval power `power`; offers the residual variance as this
    /// stamp's noise `sample` when its window is the noise's.
    pub fn record_first(
        &mut self,
        (predicted, rss): (f64, f64),
        (target, fitted, power): (f64, usize, f64),
        sample: &mut Option<NoiseSample>,
    ) {
        let Some((o, k)) = self.first() else {
            return;
        };
        let power = Some(power).filter(|&p| TaylorBias::usable(p));
        record_miss((&mut self.score[o][k], &mut self.taylor[o][k]), predicted - target, power);
        offer_noise(sample, fitted, noise_eligible(fitted, o).then_some((o as u8, rss)));
    }

    /// The first candidate's `(order, slot)`.
    fn first(&self) -> Option<(usize, usize)> {
        self.first.map(|(o, k)| (usize::from(o), usize::from(k)))
    }

    /// Smooths this stamp's sample of the edge noise (see [`offer_noise`]) into the
    /// estimate.
    pub fn add_noise_sample(&mut self, sample: Option<NoiseSample>) {
        if let Some((_, _, sample)) = sample {
            self.noise = if self.noise.is_nan() {
                sample
            } else {
                self.noise + NOISE_GAIN * (sample - self.noise)
            };
        }
    }

    /// Scores each candidate's slope at the newest stamp by its estimated mean square
    /// error: its variance for the estimated noise plus its bias, estimated from how far
    /// the next higher order through the same window moves the slope (beyond what the
    /// noise explains: for nested least-squares fits the variance of the difference is
    /// the difference of the variances), smoothed over the recent stamps.
    fn score_velocity(&mut self, windows: &mut Windows, noise: f64) {
        let slots = &self.slots[..self.len];
        // Every window scored here, factored together.
        windows.factor_many(slots.iter().filter(|s| s.vend > s.lo).map(|s| usize::from(s.stamps)));
        for (k, slot) in slots.iter().enumerate() {
            let (lo, vend) = (usize::from(slot.lo), usize::from(slot.vend));
            if vend <= lo {
                continue;
            }
            let Some((f, scale)) = windows.factored(usize::from(slot.stamps)) else {
                continue;
            };
            // One division per window, not three per candidate.
            let per_tick = 1.0 / scale;
            let per_tick2 = per_tick * per_tick;
            // Constant bounds: unrolled, every index known.
            for o in 0..ORDERS - 1 {
                if o < lo || o >= vend {
                    continue;
                }
                // How far one order more moves the slope, and the variance that adds.
                let Some((step, dq)) = f.next_slope_step(o as u8) else {
                    continue;
                };
                let q_lo = f.slope_variance_factor(o as u8) * per_tick2;
                let d = step * per_tick;
                let bias2 = d * d - noise * (dq * per_tick2);
                let vbias = &mut self.vbias[o][k];
                *vbias =
                    if vbias.is_nan() { bias2 } else { *vbias + VBIAS_GAIN * (bias2 - *vbias) };
                self.vscore[o][k] = vbias.max(0.0) + noise * q_lo;
            }
        }
    }

    /// The best candidate for position among those that fit in `available` stamps, with its
    /// score; `None` before any is scored.
    #[cfg(test)]
    pub fn best_position(&self, available: usize) -> Option<(Candidate, f64)> {
        self.best(available, &self.score)
    }

    /// The Taylor bias of the candidate of order `order` through `stamps` (if there is one).
    pub fn taylor(&self, order: u8, stamps: usize) -> Option<TaylorBias> {
        let k = self.slots[..self.len].iter().position(|s| usize::from(s.stamps) == stamps)?;
        let s = self.slots[k];
        (s.lo..s.end).contains(&order).then(|| self.taylor[usize::from(order)][k])
    }

    /// The best candidate for velocity among those that fit in `available` stamps.
    #[cfg(test)]
    pub fn best_velocity(&self, available: usize) -> Option<Candidate> {
        self.best(available, &self.vscore).map(|(c, _)| c)
    }

    /// The score of the first candidate (a fixed setting's), `None` before it is scored.
    pub fn first_score(&self) -> Option<f64> {
        self.first().map(|(o, k)| self.score[o][k]).filter(|s| !s.is_nan())
    }

    /// The candidate of order `o` in slot `k`.
    fn candidate(&self, o: usize, k: usize) -> Candidate {
        Candidate { order: o as u8, stamps: self.slots[k].stamps }
    }

    /// The best candidates among those that fit in `available` stamps: for position (the
    /// least score, with it) and for velocity (the least velocity score), `None` before
    /// any is scored; of equal scores the first, in `total_cmp`'s order. One pass over the
    /// candidates.
    pub fn best_both(&self, available: usize) -> (Option<(Candidate, f64)>, Option<Candidate>) {
        // The windows ascend: those that fit are a prefix (all, once the history is full).
        let fitting = if available >= self.max_stamps {
            self.len
        } else {
            self.slots[..self.len].iter().take_while(|s| usize::from(s.stamps) <= available).count()
        };
        let orders = usize::from(self.orders.0)..usize::from(self.orders.1).min(ORDERS);
        // The first least by `<`, from +inf: selects (`minsd`, `cmov`), not branches the
        // predictor misses whenever the best candidate changes. `NaN` (unscored, absent)
        // is never less.
        let (mut position, mut velocity) = ((f64::INFINITY, NONE), (f64::INFINITY, NONE));
        for o in orders.clone() {
            let scores = self.score[o][..fitting].iter().zip(&self.vscore[o][..fitting]);
            for (k, (&p, &v)) in scores.enumerate() {
                let i = o * SLOTS + k;
                position = if p < position.0 { (p, i) } else { position };
                velocity = if v < velocity.0 { (v, i) } else { velocity };
            }
        }
        // `<` orders any two scores as `total_cmp` does except +0 and -0, and never picks
        // +inf: when the least is 0 or nothing was picked, the exact search (rare).
        let exact = |(least, i): (f64, usize), scores: &[[f64; SLOTS]; ORDERS]| {
            if i == NONE || least == 0.0 {
                least_in_total_order(scores, orders.clone(), fitting)
            } else {
                Some(i)
            }
        };
        let pick =
            |i: usize| (self.candidate(i / SLOTS, i % SLOTS), self.score[i / SLOTS][i % SLOTS]);
        let position = exact(position, &self.score).map(pick);
        (position, exact(velocity, &self.vscore).map(|i| pick(i).0))
    }

    /// The candidates in their order, `(order, slot)`.
    #[cfg(test)]
    fn indices(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..ORDERS).flat_map(move |o| {
            (0..self.len)
                .filter(move |&k| (self.slots[k].lo..self.slots[k].end).contains(&(o as u8)))
                .map(move |k| (o, k))
        })
    }

    /// The candidates, in their order.
    #[cfg(test)]
    fn candidates(&self) -> impl Iterator<Item = Candidate> + '_ {
        self.indices().map(|(o, k)| self.candidate(o, k))
    }

    #[cfg(test)]
    fn best(&self, available: usize, key: &[[f64; SLOTS]; ORDERS]) -> Option<(Candidate, f64)> {
        self.indices()
            .filter(|&(o, k)| usize::from(self.slots[k].stamps) <= available && !key[o][k].is_nan())
            .min_by(|&(a, i), &(b, j)| key[a][i].total_cmp(&key[b][j]))
            .map(|(o, k)| (self.candidate(o, k), self.score[o][k]))
    }
}

/// No candidate's index (`order * SLOTS + slot`).
const NONE: usize = usize::MAX;

/// The index (`order * SLOTS + slot`) of the first least of `scores` in `total_cmp`'s
/// order over `orders` and the first `fitting` slots, `NaN` excluded; `None` if all are.
fn least_in_total_order(
    scores: &[[f64; SLOTS]; ORDERS],
    orders: core::ops::Range<usize>,
    fitting: usize,
) -> Option<usize> {
    let mut best: Option<(f64, usize)> = None;
    for o in orders {
        for (k, &s) in scores[o][..fitting].iter().enumerate() {
            if !s.is_nan() && best.is_none_or(|(b, _)| s.total_cmp(&b).is_lt()) {
                best = Some((s, o * SLOTS + k));
            }
        }
    }
    best.map(|(_, i)| i)
}

/// A stamp's sample of the edge noise: (stamps fitted, order, residual variance) of the
/// highest order through the shortest window of at least [`NOISE_WINDOW`] stamps.
pub(crate) type NoiseSample = (usize, u8, f64);

/// Adds a candidate's one-interval `miss` (counts) to its `(score, taylor)`, with the
/// Taylor bias' interval power `power` (`None` where it is not
/// [`usable`](TaylorBias::usable)).
#[inline(always)]
fn record_miss((score, taylor): (&mut f64, &mut TaylorBias), miss: f64, power: Option<f64>) {
    if let Some(power) = power {
        taylor.add_at_usable_power(miss, power, SCORE_GAIN);
    }
    *score =
        if score.is_nan() { miss * miss } else { *score + SCORE_GAIN * (miss * miss - *score) };
}

/// Whether the residual of order `o` through `fitted` stamps samples the edge noise: a
/// window of at least [`NOISE_WINDOW`] stamps with two degrees of freedom or more.
#[inline(always)]
fn noise_eligible(fitted: usize, o: usize) -> bool {
    fitted >= NOISE_WINDOW && fitted >= o + 3
}

/// Offers the residual `rss` of the highest eligible order `o` of a window through
/// `fitted` stamps (`(o, rss)`, if any) as this stamp's noise `sample`: it replaces the
/// sample when its window is shorter, or as short and its order higher.
#[inline(always)]
fn offer_noise(sample: &mut Option<NoiseSample>, fitted: usize, offer: Option<(u8, f64)>) {
    let Some((o, rss)) = offer else {
        return;
    };
    let better = |&(f, so, _): &NoiseSample| (fitted, so) < (f, o);
    if sample.as_ref().is_none_or(better) {
        let dof = fitted - usize::from(o) - 1;
        *sample = Some((fitted, o, rss / dof as f64));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_candidates_are_every_order_with_every_window_that_holds_it_orders_first() {
        let listed: Vec<(u8, u8)> =
            Selector::adaptive(3, 32).candidates().map(|c| (c.order, c.stamps)).collect();
        let mut want = Vec::new();
        for order in 1..=3u8 {
            want.extend(LADDER.iter().filter(|&&n| n > order).map(|&n| (order, n)));
        }
        assert_eq!(listed, want);
        let five: Vec<(u8, u8)> =
            Selector::adaptive(2, 5).candidates().map(|c| (c.order, c.stamps)).collect();
        assert_eq!(five, [(1, 2), (1, 3), (1, 4), (1, 5), (2, 3), (2, 4), (2, 5)]);
        let fixed: Vec<Candidate> = Selector::fixed(3, 5).candidates().collect();
        assert_eq!(fixed, [Candidate { order: 3, stamps: 5 }]);
        assert_eq!(Selector::fixed(3, 5).first(), Some((3, 0)));
        assert_eq!(Selector::adaptive(3, 16).max_stamps(), 16);
    }

    #[test]
    fn the_slope_is_scored_for_every_candidate_whose_next_order_fits_its_window() {
        for s in [Selector::adaptive(3, 32), Selector::adaptive(2, 5), Selector::fixed(3, 5)] {
            for (o, k) in s.indices() {
                let slot = s.slots[k];
                let scored = o + 1 < ORDERS && usize::from(slot.stamps) >= o + 2;
                let listed = (usize::from(slot.lo)..usize::from(slot.vend)).contains(&o);
                assert_eq!(listed, scored, "order {o} window {}", slot.stamps);
            }
        }
    }

    #[test]
    fn one_pass_finds_the_first_least_scores_as_separate_searches_do() {
        let mut s = Selector::adaptive(3, 32);
        // Scores with ties (0 and repeats), unscored candidates and both signs of zero.
        let values = [f64::NAN, 0.0, 0.3, 0.0, 1e-9, 0.3, -0.0, f64::NAN, 2.0, 1e-9];
        let indices: Vec<(usize, usize)> = s.indices().collect();
        for (i, &(o, k)) in indices.iter().enumerate() {
            s.score[o][k] = values[i % values.len()];
            s.vscore[o][k] = values[(3 * i + 1) % values.len()];
        }
        for available in [0, 2, 3, 5, 8, 16, 32] {
            let (p, v) = s.best_both(available);
            let key = |c: Option<Candidate>| c.map(|c| (c.order, c.stamps));
            assert_eq!(key(p.map(|p| p.0)), key(s.best_position(available).map(|p| p.0)));
            assert_eq!(p.map(|p| p.1.to_bits()), s.best_position(available).map(|p| p.1.to_bits()));
            assert_eq!(key(v), key(s.best_velocity(available)), "available {available}");
        }
        assert!(s.best_both(0).0.is_none());
        // Only +inf and unscored: `<` from +inf picks nothing, so the exact search gives the
        // first +inf, as `total_cmp`'s `min_by` does.
        for (i, &(o, k)) in indices.iter().enumerate() {
            s.score[o][k] = [f64::NAN, f64::INFINITY][i % 2];
            s.vscore[o][k] = [f64::INFINITY, f64::NAN][i % 2];
        }
        for available in [2, 5, 32] {
            let (p, v) = s.best_both(available);
            let key = |c: Option<Candidate>| c.map(|c| (c.order, c.stamps));
            assert_eq!(key(p.map(|p| p.0)), key(s.best_position(available).map(|p| p.0)));
            assert_eq!(key(v), key(s.best_velocity(available)), "available {available}");
        }
        let (p, v) = s.best_both(32);
        assert_eq!(p.map(|p| p.1), Some(f64::INFINITY));
        assert!(v.is_some());
    }

    #[test]
    fn the_noise_sample_is_the_highest_order_through_the_shortest_window_of_eight() {
        let mut sample = None;
        // Seven stamps: too short; then eight, order 1 and 3 (5 stamps more than order 3's
        // terms), then ten (longer: not taken), then eight again with order 2 (lower: not
        // taken).
        offer_noise(&mut sample, 7, noise_eligible(7, 1).then_some((1, 1.0)));
        assert_eq!(sample, None);
        offer_noise(&mut sample, 8, noise_eligible(8, 1).then_some((1, 6.0)));
        assert_eq!(sample, Some((8, 1, 1.0)));
        offer_noise(&mut sample, 8, noise_eligible(8, 3).then_some((3, 8.0)));
        assert_eq!(sample, Some((8, 3, 2.0)));
        offer_noise(&mut sample, 10, noise_eligible(10, 3).then_some((3, 1.0)));
        offer_noise(&mut sample, 8, noise_eligible(8, 2).then_some((2, 1.0)));
        assert_eq!(sample, Some((8, 3, 2.0)));
        assert!(!noise_eligible(8, 6) && noise_eligible(8, 5));
    }
}
