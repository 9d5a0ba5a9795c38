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

/// The most candidates a selector holds.
pub(crate) const MAX_CANDIDATES: usize = 36;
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

/// One fit setting and how well it has predicted.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Candidate {
    pub order: u8,
    pub stamps: u8,
    /// Mean square one-interval miss, counts² (`NaN` before the first).
    score: f64,
    /// The misses as the next Taylor term of the newest intervals.
    taylor: TaylorBias,
    /// Estimated mean square velocity error, (counts/tick)².
    vscore: f64,
    /// Estimated square bias of the slope, (counts/tick)² (`NaN` before the first).
    vbias: f64,
}

/// A scored set of candidates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Selector {
    cands: [Candidate; MAX_CANDIDATES],
    len: usize,
    /// Estimated variance of a stamp's position, counts² (`NaN` before the first).
    noise: f64,
    /// The newest stamp last scored against: (time, count).
    scored: Option<(u64, i64)>,
    /// Whether the velocity is chosen too (an adaptive selector).
    adaptive: bool,
    /// The candidates by window, windows ascending: each window is factored once a cycle
    /// for all its orders.
    groups: [Group; MAX_CANDIDATES],
    groups_len: usize,
    /// The groups with a velocity score, each with the orders it scores (fixed by the
    /// candidate set: made once, with the groups).
    vgroups: [VelocityGroup; MAX_CANDIDATES],
    vgroups_len: usize,
}

/// The candidates of one window whose slope is scored: those whose next order fits in it.
#[derive(Clone, Copy, Debug, Default)]
struct VelocityGroup {
    stamps: u8,
    /// `(order, candidate index)`, orders ascending; the first `len`.
    members: [(u8, u8); ORDERS],
    len: usize,
}

/// The candidates that share one window.
#[derive(Clone, Copy, Debug, Default)]
struct Group {
    stamps: u8,
    /// `member[o]`: the index of the candidate of order `o` with this window.
    member: [Option<u8>; ORDERS],
    /// The same as `(order, candidate index)`, orders ascending; the first `len`.
    members: [(u8, u8); ORDERS],
    len: usize,
}

/// Orders a candidate can have, 0 to [`MAX_ORDER`](crate::MAX_ORDER).
const ORDERS: usize = crate::MAX_ORDER as usize + 1;

impl Selector {
    /// The one fixed setting `order` through `stamps`.
    pub fn fixed(order: u8, stamps: u8) -> Selector {
        let mut s = Selector::empty();
        s.cands[0] = Candidate::new(order, stamps);
        s.len = 1;
        s.group();
        s
    }

    /// Every order from 1 to `max_order` (at most 3) with every window of the ladder up to
    /// `max_stamps`.
    pub fn adaptive(max_order: u8, max_stamps: u8) -> Selector {
        let mut s = Selector::empty();
        s.adaptive = true;
        for order in 1..=max_order.min(3) {
            for &n in LADDER.iter().filter(|&&n| n > order && n <= max_stamps) {
                if s.len < MAX_CANDIDATES {
                    s.cands[s.len] = Candidate::new(order, n);
                    s.len += 1;
                }
            }
        }
        s.group();
        s
    }

    /// Sorts the candidates into groups by window.
    fn group(&mut self) {
        for n in 0..=u8::MAX {
            let mut g = Group { stamps: n, ..Group::default() };
            for (i, c) in self.cands[..self.len].iter().enumerate() {
                if c.stamps == n {
                    if let Some(slot) = g.member.get_mut(usize::from(c.order)) {
                        *slot = Some(i as u8);
                    }
                }
            }
            for (o, m) in g.member.iter().enumerate() {
                if let Some(i) = *m {
                    g.members[g.len] = (o as u8, i);
                    g.len += 1;
                }
            }
            if g.len > 0 && self.groups_len < MAX_CANDIDATES {
                self.groups[self.groups_len] = g;
                self.groups_len += 1;
            }
        }
        self.vgroups_len = 0;
        for g in &self.groups[..self.groups_len] {
            let mut v = VelocityGroup { stamps: g.stamps, ..VelocityGroup::default() };
            for (o, m) in g.member.iter().enumerate() {
                // Scored where the next order fits in the window.
                if let Some(i) = m.filter(|_| o + 1 < ORDERS && usize::from(g.stamps) >= o + 2) {
                    v.members[v.len] = (o as u8, i);
                    v.len += 1;
                }
            }
            if v.len > 0 {
                self.vgroups[self.vgroups_len] = v;
                self.vgroups_len += 1;
            }
        }
    }

    fn empty() -> Selector {
        Selector {
            cands: [Candidate::default(); MAX_CANDIDATES],
            len: 0,
            noise: f64::NAN,
            scored: None,
            adaptive: false,
            groups: [Group::default(); MAX_CANDIDATES],
            groups_len: 0,
            vgroups: [VelocityGroup::default(); MAX_CANDIDATES],
            vgroups_len: 0,
        }
    }

    /// The candidates.
    pub fn candidates(&self) -> &[Candidate] {
        &self.cands[..self.len]
    }

    /// Forgets every score.
    pub fn reset(&mut self) {
        for c in &mut self.cands[..self.len] {
            c.score = f64::NAN;
            c.taylor = TaylorBias::default();
            c.vscore = f64::NAN;
            c.vbias = f64::NAN;
        }
        self.noise = f64::NAN;
        self.scored = None;
    }

    /// The largest window any candidate uses.
    pub fn max_stamps(&self) -> usize {
        self.candidates().iter().map(|c| usize::from(c.stamps)).max().unwrap_or(1)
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
        // The Taylor bias' power of that interval, per order (the same for every window).
        let powers: [f64; ORDERS] =
            core::array::from_fn(|o| TaylorBias::interval_power(interval, o as u8));
        for g in &self.groups[..self.groups_len] {
            // The window with the new stamp; a long one the history cannot hold with one
            // stamp more is tested through one stamp less (the longest windows differ
            // little, and without this the 16-stamp fit, the best one under heavy edge
            // noise, would never be chosen).
            let n = usize::from(g.stamps);
            let w = (n + 1).min(depth);
            if !(w > n || n >= PROXY_FROM) {
                continue;
            }
            // The orders with a stamp to spare beyond their terms: a prefix of the members,
            // orders ascending.
            let members = &g.members[..g.len];
            let scored = members.iter().take_while(|&&(o, _)| w >= usize::from(o) + 2).count();
            let Some(&(top, _)) = members[..scored].last() else {
                continue;
            };
            let top = usize::from(top);
            // Every order's prediction of the newest stamp and residual at once: from the
            // window's factor made at the previous stamp when it is at hand (one stamp
            // came since), else from the older stamps' sums, factored now.
            let (values, target, fitted) = match windows.prior(n) {
                Some((prior, u, y)) => (prior.values_at(u, top), y, n),
                None => {
                    let (m, _) = windows.moments(w);
                    let mut older = Factor::EMPTY;
                    older.refactor(&m.without_newest(), top + 1);
                    // In the newest stamp's frame: it is at u = 0, y = 0.
                    (older.values_at(0.0, top), 0.0, w - 1)
                }
            };
            for &(o, i) in &members[..scored] {
                let o = usize::from(o);
                let Some(value) = values[o] else {
                    continue;
                };
                let c = &mut self.cands[usize::from(i)];
                c.record_miss(value, (target, fitted, powers[o]), &mut noise_sample);
            }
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

    /// The first candidate (a fixed setting's one), to record its miss.
    pub fn first_mut(&mut self) -> Option<&mut Candidate> {
        self.cands[..self.len].first_mut()
    }

    /// Smooths this stamp's sample of the edge noise (see [`Candidate::record_miss`]) into
    /// the estimate.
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
        let groups = &self.vgroups[..self.vgroups_len];
        // Every window scored here, factored together.
        windows.factor_many(groups.iter().map(|g| usize::from(g.stamps)));
        for g in groups {
            let Some((f, scale)) = windows.factored(usize::from(g.stamps)) else {
                continue;
            };
            // One division per window, not three per candidate.
            let per_tick = 1.0 / scale;
            let per_tick2 = per_tick * per_tick;
            for &(o, i) in &g.members[..g.len] {
                // How far one order more moves the slope, and the variance that adds.
                let Some((step, dq)) = f.next_slope_step(o) else {
                    continue;
                };
                let c = &mut self.cands[usize::from(i)];
                let q_lo = f.slope_variance_factor(o) * per_tick2;
                let d = step * per_tick;
                let bias2 = d * d - noise * (dq * per_tick2);
                c.vbias =
                    if c.vbias.is_nan() { bias2 } else { c.vbias + VBIAS_GAIN * (bias2 - c.vbias) };
                c.vscore = c.vbias.max(0.0) + noise * q_lo;
            }
        }
    }

    /// The best candidate for position among those that fit in `available` stamps, with its
    /// score; `None` before any is scored.
    #[cfg(test)]
    pub fn best_position(&self, available: usize) -> Option<(Candidate, f64)> {
        self.best(available, |c| c.score).map(|c| (c, c.score))
    }

    /// The Taylor bias of the candidate of order `order` through `stamps` (if there is one).
    pub fn taylor(&self, order: u8, stamps: usize) -> Option<TaylorBias> {
        self.candidates()
            .iter()
            .find(|c| c.order == order && usize::from(c.stamps) == stamps)
            .map(|c| c.taylor)
    }

    /// The best candidate for velocity among those that fit in `available` stamps.
    #[cfg(test)]
    pub fn best_velocity(&self, available: usize) -> Option<Candidate> {
        self.best(available, |c| c.vscore)
    }

    /// The score of the first candidate (a fixed setting's), `None` before it is scored.
    pub fn first_score(&self) -> Option<f64> {
        self.candidates().first().map(|c| c.score).filter(|s| !s.is_nan())
    }

    /// The best candidates among those that fit in `available` stamps: for position (the
    /// least score, with it) and for velocity (the least velocity score), `None` before
    /// any is scored; of equal scores the first. One pass over the candidates.
    pub fn best_both(&self, available: usize) -> (Option<(Candidate, f64)>, Option<Candidate>) {
        // Keys in `total_cmp`'s order as integers, an unscored or too long candidate last:
        // the comparisons become selects, not branches the predictor misses whenever the
        // best candidate changes.
        let key = |x: f64, fits: bool| {
            let b = x.to_bits() as i64;
            let ordered = b ^ (((b >> 63) as u64) >> 1) as i64;
            if fits && !x.is_nan() {
                ordered
            } else {
                i64::MAX
            }
        };
        let (mut position, mut velocity) = ((i64::MAX, 0usize), (i64::MAX, 0usize));
        for (i, c) in self.candidates().iter().enumerate() {
            let fits = usize::from(c.stamps) <= available;
            let (p, v) = (key(c.score, fits), key(c.vscore, fits));
            // The first least key, as `min_by` gives it.
            position = if p < position.0 { (p, i) } else { position };
            velocity = if v < velocity.0 { (v, i) } else { velocity };
        }
        let pick = |(k, i): (i64, usize)| (k < i64::MAX).then(|| self.cands[i]);
        (pick(position).map(|c| (c, c.score)), pick(velocity))
    }

    #[cfg(test)]
    fn best(&self, available: usize, key: impl Fn(&Candidate) -> f64) -> Option<Candidate> {
        self.candidates()
            .iter()
            .filter(|c| usize::from(c.stamps) <= available && !key(c).is_nan())
            .min_by(|a, b| key(a).total_cmp(&key(b)))
            .copied()
    }
}

/// A stamp's sample of the edge noise: (stamps fitted, order, residual variance) of the
/// highest order through the shortest window of at least [`NOISE_WINDOW`] stamps.
pub(crate) type NoiseSample = (usize, u8, f64);

impl Candidate {
    /// Records the candidate's prediction of the newest stamp, `(predicted, rss)` (its fit's
    /// value there and residual sum of squares, through `fitted` stamps), against the
    /// stamp's position `target`, with the Taylor bias' interval power `power`; offers the
    /// residual variance as this stamp's noise `sample` when its window is the noise's.
    pub fn record_miss(
        &mut self,
        (predicted, rss): (f64, f64),
        (target, fitted, power): (f64, usize, f64),
        sample: &mut Option<NoiseSample>,
    ) {
        let c = self;
        let miss = predicted - target;
        c.taylor.add_at_power(miss, power, SCORE_GAIN);
        c.score = if c.score.is_nan() {
            miss * miss
        } else {
            c.score + SCORE_GAIN * (miss * miss - c.score)
        };
        let dof = fitted - usize::from(c.order) - 1;
        let better = |&(f, o, _): &NoiseSample| (fitted, o) < (f, c.order);
        if fitted >= NOISE_WINDOW && dof >= 2 && sample.as_ref().is_none_or(better) {
            *sample = Some((fitted, c.order, rss / dof as f64));
        }
    }

    fn new(order: u8, stamps: u8) -> Candidate {
        Candidate {
            order,
            stamps,
            score: f64::NAN,
            taylor: TaylorBias::default(),
            vscore: f64::NAN,
            vbias: f64::NAN,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_candidate_is_in_exactly_one_group_of_its_window() {
        for s in [Selector::adaptive(3, 32), Selector::adaptive(2, 5), Selector::fixed(3, 5)] {
            let mut seen = [0usize; MAX_CANDIDATES];
            let groups = &s.groups[..s.groups_len];
            for g in groups {
                for (o, m) in g.member.iter().enumerate() {
                    if let Some(i) = m {
                        let c = s.cands[usize::from(*i)];
                        assert_eq!((usize::from(c.order), c.stamps), (o, g.stamps));
                        seen[usize::from(*i)] += 1;
                    }
                }
            }
            assert!(seen[..s.len].iter().all(|&k| k == 1), "{seen:?}");
            // Windows ascending, each once.
            assert!(groups.windows(2).all(|w| w[0].stamps < w[1].stamps));
        }
        assert_eq!(Selector::adaptive(3, 32).groups_len, LADDER.len());
    }

    #[test]
    fn the_velocity_groups_hold_every_candidate_whose_next_order_fits_its_window() {
        for s in [Selector::adaptive(3, 32), Selector::adaptive(2, 5), Selector::fixed(3, 5)] {
            let mut listed = [0usize; MAX_CANDIDATES];
            for g in &s.vgroups[..s.vgroups_len] {
                assert!(g.len > 0);
                for &(o, i) in &g.members[..g.len] {
                    let c = s.cands[usize::from(i)];
                    assert_eq!((c.order, c.stamps), (o, g.stamps));
                    listed[usize::from(i)] += 1;
                }
            }
            for (i, c) in s.candidates().iter().enumerate() {
                let scored = usize::from(c.order) + 1 < ORDERS && c.stamps >= c.order + 2;
                assert_eq!(listed[i], usize::from(scored), "order {} window {}", c.order, c.stamps);
            }
        }
    }

    #[test]
    fn one_pass_finds_the_first_least_scores_as_separate_searches_do() {
        let mut s = Selector::adaptive(3, 32);
        // Scores with ties (0 and repeats), unscored candidates and both signs of zero.
        let values = [f64::NAN, 0.0, 0.3, 0.0, 1e-9, 0.3, -0.0, f64::NAN, 2.0, 1e-9];
        for (k, c) in s.cands[..s.len].iter_mut().enumerate() {
            c.score = values[k % values.len()];
            c.vscore = values[(3 * k + 1) % values.len()];
        }
        for available in [0, 2, 3, 5, 8, 16, 32] {
            let (p, v) = s.best_both(available);
            let key = |c: Option<Candidate>| c.map(|c| (c.order, c.stamps));
            assert_eq!(key(p.map(|p| p.0)), key(s.best_position(available).map(|p| p.0)));
            assert_eq!(key(v), key(s.best_velocity(available)), "available {available}");
        }
        assert!(s.best_both(0).0.is_none());
    }
}
