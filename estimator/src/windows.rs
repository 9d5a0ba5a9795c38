//! The windows of one cycle: the power sums of the newest stamps (one pass, every window a
//! prefix of it) and each window's factored normal matrix, computed at most once per
//! newest stamp however many candidates, fits, checks and cycles use it; the factors made
//! at the previous newest stamp are kept beside them, so that a window's fit through the
//! stamps before the newest one (what the selector scores) costs no factorization.

use crate::history::MAX_STAMPS;
use crate::moments::{Factor, Moments};
use crate::poly_fit::local_time;
use crate::{PolyFit, Stamp, StampHistory};

/// Prefix sums of the newest stamps and the factors of the windows asked for so far, and
/// the factors made at the previous newest stamp.
///
/// The estimator keeps one as scratch and refills it each cycle ([`fill`](Self::fill)):
/// at some 20 KB it is not worth building and moving on the stack every cycle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Windows {
    /// `sums[n]`: the newest `n` stamps, in the history's base time scale.
    sums: [Moments; MAX_STAMPS + 2],
    /// `(t, position relative to the newest)` of the `k`-th newest stamp.
    points: [(u64, f64); MAX_STAMPS + 1],
    /// The offset the `k`-th newest stamp had (see [`same_offsets`](Self::same_offsets)).
    offsets: [f64; MAX_STAMPS + 1],
    depth: usize,
    base: f64,
    /// Terms to factor each window to (the highest order any use needs, plus one).
    terms: usize,
    /// Whether factors carry the slope's variance factors (only the adaptive velocity
    /// score asks for them).
    slopes: bool,
    /// `factors[b][n]`: the newest `n` stamps in the time scale `scales[b][n]` (the base
    /// scale of the fill that made them), once
    /// asked for (`factored[b][n]`); buffer `cur` for the newest stamp, the other for the
    /// newest stamp before it (`previous`).
    factors: [[Factor; MAX_STAMPS + 2]; 2],
    factored: [[bool; MAX_STAMPS + 2]; 2],
    scales: [[f64; MAX_STAMPS + 2]; 2],
    cur: usize,
    newest: Stamp,
    /// The sums of the whole depth when the current factors were made.
    made_from: Moments,
    /// The newest stamp when the other buffer's factors were made.
    previous: Option<Stamp>,
    /// Whether `previous` is the second-newest stamp now (one stamp came since).
    prior_valid: bool,
}

impl Windows {
    /// Empty windows (no stamps).
    pub fn new() -> Windows {
        Windows {
            sums: [Moments::default(); MAX_STAMPS + 2],
            points: [(0, 0.0); MAX_STAMPS + 1],
            offsets: [0.0; MAX_STAMPS + 1],
            depth: 0,
            base: 1.0,
            terms: 0,
            slopes: false,
            factors: [[Factor::EMPTY; MAX_STAMPS + 2]; 2],
            factored: [[false; MAX_STAMPS + 2]; 2],
            scales: [[1.0; MAX_STAMPS + 2]; 2],
            cur: 0,
            newest: Stamp::default(),
            made_from: Moments::default(),
            previous: None,
            prior_valid: false,
        }
    }

    /// Forgets every factor, the previous stamp's too (after the history was cleared).
    pub fn forget(&mut self) {
        self.factored = [[false; MAX_STAMPS + 2]; 2];
        self.previous = None;
        self.prior_valid = false;
        self.depth = 0;
    }

    /// One pass over the newest `depth` stamps of `history` (`offset` gives each its
    /// correction), factoring windows to `terms` terms (with the slope's variance factors
    /// if `slopes`) when asked. The factors stay while the stamps' sums are the same (a
    /// cycle without a new stamp); a new newest stamp keeps the old ones as the prior.
    pub fn fill<const N: usize>(
        &mut self,
        history: &StampHistory<N>,
        newest: &Stamp,
        (depth, terms, slopes): (usize, usize, bool),
        offset: &impl Fn(&Stamp) -> f64,
    ) {
        let depth = depth.min(history.len()).min(MAX_STAMPS + 1);
        let oldest = history.newest(depth.saturating_sub(1)).map_or(newest.t, |s| s.t);
        let base = newest.t.saturating_sub(oldest).max(1) as f64;
        let key = |s: &Stamp| (s.t, s.count);
        let moved = self.depth == 0 || key(newest) != key(&self.newest);
        if moved {
            if self.depth > 0 {
                self.previous = Some(self.newest);
            }
            self.cur ^= 1;
            self.factored[self.cur] = [false; MAX_STAMPS + 2];
        }
        let previous = history.newest(1).map(key);
        self.prior_valid = previous.is_some() && previous == self.previous.as_ref().map(key);
        let same = !moved
            && (depth, base, terms, slopes) == (self.depth, self.base, self.terms, self.slopes);
        self.depth = depth;
        self.base = base;
        self.terms = terms;
        self.slopes = slopes;
        self.newest = *newest;
        self.sums[0] = Moments::default();
        // The running sum stays in registers; each prefix is stored as it is made.
        let mut sum = Moments::default();
        for k in 0..depth {
            let Some(s) = history.newest(k) else {
                self.depth = k;
                break;
            };
            let s = Stamp { offset: offset(s), ..*s };
            let y = s.position_from(newest);
            self.points[k] = (s.t, y);
            self.offsets[k] = s.offset;
            sum.add(local_time(s.t, newest.t, base), y);
            self.sums[k + 1] = sum;
        }
        // The same stamps give the same factors: keep them.
        if !(same && self.sums[self.depth] == self.made_from) {
            self.factored[self.cur] = [false; MAX_STAMPS + 2];
            self.made_from = self.sums[self.depth];
        }
    }

    /// Whether `offset` gives every stamp of `history` the windows hold the offset it had
    /// at the last [`fill`](Self::fill) (compared bit for bit), the newest excepted (the
    /// caller compares that one with the rest of the stamp).
    pub fn same_offsets<const N: usize>(
        &self,
        history: &StampHistory<N>,
        offset: &impl Fn(&Stamp) -> f64,
    ) -> bool {
        (1..self.depth).all(|k| {
            history.newest(k).is_some_and(|s| offset(s).to_bits() == self.offsets[k].to_bits())
        })
    }

    /// Stamps the windows can hold.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Ticks from the `k`-th newest stamp to the newest (`k < depth`).
    pub fn span(&self, k: usize) -> u64 {
        self.newest.t.saturating_sub(self.points[k].0)
    }

    /// The sums of the newest `n` stamps (`1 ≤ n ≤ depth`) and their time scale: the
    /// history's base scale (the span of the whole depth) for every window. A fit does not
    /// depend on the time scale, and `L D Lᵀ` is the same under a diagonal scaling up to
    /// round-off, so the windows share one scale and need no rescaled copy of their sums.
    pub fn moments(&self, n: usize) -> (&Moments, f64) {
        (&self.sums[n], self.base)
    }

    /// The factored window of the newest `n` stamps and its time scale; `None` beyond the
    /// depth.
    pub fn factor(&mut self, n: usize) -> Option<(&Factor, f64)> {
        if n == 0 || n > self.depth {
            return None;
        }
        let b = self.cur;
        if !self.factored[b][n] {
            // n stamps determine at most n terms.
            self.factors[b][n].refactor_with(&self.sums[n], self.terms.min(n), self.slopes);
            self.scales[b][n] = self.base;
            self.factored[b][n] = true;
        }
        Some((&self.factors[b][n], self.scales[b][n]))
    }

    /// Factors the windows of `ns` stamps not yet factored, one after the other in one loop
    /// (each window factored and, if asked, its slope factored while the
    /// next one's start: the out-of-order core overlaps one window's divisions with the
    /// next window's sums): the same factors [`factor`](Self::factor) would make.
    pub fn factor_many(&mut self, ns: impl IntoIterator<Item = usize>) {
        let b = self.cur;
        for n in ns {
            if n == 0 || n > self.depth || self.factored[b][n] {
                continue;
            }
            // n stamps determine at most n terms.
            self.factors[b][n].refactor_with(&self.sums[n], self.terms.min(n), self.slopes);
            self.scales[b][n] = self.base;
            self.factored[b][n] = true;
        }
    }

    /// The factored window of the newest `n` stamps and its time scale if it was factored
    /// ([`factor`](Self::factor), [`factor_many`](Self::factor_many)) since the last fill
    /// that changed the stamps; `None` otherwise.
    pub fn factored(&self, n: usize) -> Option<(&Factor, f64)> {
        let b = self.cur;
        (n > 0 && n <= self.depth && self.factored[b][n])
            .then(|| (&self.factors[b][n], self.scales[b][n]))
    }

    /// The factored window of `n` stamps as it was at the previous newest stamp, if that is
    /// the second-newest now and the window was factored then; with the newest stamp's time
    /// and position in that window's frame (local time `u > 0`, position relative to the
    /// previous newest stamp). Its fit, evaluated there, is the one-stamp-ahead prediction
    /// the selector scores.
    pub fn prior(&self, n: usize) -> Option<(&Factor, f64, f64)> {
        let b = self.cur ^ 1;
        if !self.prior_valid || n >= self.factored[b].len() || !self.factored[b][n] {
            return None;
        }
        let previous = self.previous.as_ref()?;
        let u = local_time(self.newest.t, previous.t, self.scales[b][n]);
        Some((&self.factors[b][n], u, self.newest.position_from(previous)))
    }

    /// The fit of the newest `n` stamps at `order`, or at the highest lower order that is
    /// not degenerate; its residual is left at 0 (see [`residual`](Self::residual)).
    pub fn fit(&mut self, order: u8, n: usize) -> Option<PolyFit> {
        let newest = self.newest;
        let (f, scale) = self.factor(n)?;
        (0..=order)
            .rev()
            .find_map(|o| f.solve(o).map(|c| PolyFit::from_coeffs(c.c, o, n, &newest, scale)))
    }

    /// Sets `fit`'s residual from the stamps it was fitted through.
    pub fn residual(&self, fit: &mut PolyFit) {
        let n = usize::from(fit.stamps()).min(self.depth);
        fit.rms_residual(self.points[..n].iter().copied());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Transition, TriggerMode};

    /// A history of a shaft accelerating up through `n` edges, with uneven intervals.
    fn history(n: usize) -> StampHistory<16> {
        let mut h = StampHistory::new(TriggerMode::Normal);
        let mut t = 5_000_000_000u64;
        for k in 0..n as i64 {
            t += 4000 - 90 * k as u64 + (k as u64 % 3) * 170;
            h.push(Transition { t, count: k + 1 }).unwrap();
        }
        h
    }

    fn fill(w: &mut Windows, h: &StampHistory<16>) {
        let newest = *h.newest(0).unwrap();
        w.fill(h, &newest, (17, 5, true), &|_: &Stamp| 0.0);
    }

    #[test]
    fn the_previous_stamps_fit_predicts_the_new_stamp_as_a_fit_through_the_older_stamps() {
        let mut w = Windows::new();
        let before = history(12);
        fill(&mut w, &before);
        for n in [3, 5, 8] {
            assert!(w.factor(n).is_some());
        }
        let after = history(13);
        fill(&mut w, &after);
        for n in [3, 5, 8] {
            let (prior, u, y) = w.prior(n).unwrap();
            assert!(u > 0.0 && y > 0.0, "window {n}: u {u}, y {y}");
            // The same fit made now from the sums of the stamps before the newest.
            let (m, _) = w.moments(n + 1);
            let mut older = Factor::EMPTY;
            older.refactor(&m.without_newest(), 4);
            let (now, then) = (older.values_at(0.0, 3), prior.values_at(u, 3));
            for o in 1..=3.min(n - 1) {
                let (a, rss_a) = now[o].unwrap();
                let (b, rss_b) = then[o].unwrap();
                assert!((a - (b - y)).abs() < 1e-9, "window {n} order {o}: {a} vs {}", b - y);
                assert!((rss_a - rss_b).abs() < 1e-9, "window {n} order {o}");
            }
        }
        // A window not factored at the previous stamp has no prior.
        assert!(w.prior(6).is_none());
        // Two stamps at once: the previous stamp's fits are no prior any more.
        fill(&mut w, &history(15));
        assert!(w.prior(5).is_none());
    }
}
