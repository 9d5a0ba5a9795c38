//! The windows of one cycle: the power sums of the newest stamps (one pass, every window a
//! prefix of it) and each window's factored normal matrix, computed at most once a cycle
//! however many candidates, fits and checks use it.

use crate::history::MAX_STAMPS;
use crate::moments::{Factor, Moments};
use crate::poly_fit::local_time;
use crate::{PolyFit, Stamp, StampHistory};

/// Prefix sums of the newest stamps and the factors of the windows asked for so far.
///
/// The estimator keeps one as scratch and refills it each cycle ([`fill`](Self::fill)):
/// at some 8 KB it is not worth building and moving on the stack every cycle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Windows {
    /// `sums[n]`: the newest `n` stamps, in the history's base time scale.
    sums: [Moments; MAX_STAMPS + 2],
    /// `span[k]`: ticks from the `k`-th newest stamp to the newest.
    span: [u64; MAX_STAMPS + 1],
    /// `(t, position relative to the newest)` of the `k`-th newest stamp.
    points: [(u64, f64); MAX_STAMPS + 1],
    depth: usize,
    base: f64,
    /// Terms to factor each window to (the highest order any use needs, plus one).
    terms: usize,
    /// Whether factors carry the slope's variance factors (only the adaptive velocity
    /// score asks for them).
    slopes: bool,
    /// `factors[n]`: the newest `n` stamps in their own time scale, once asked for
    /// (`factored[n]`).
    factors: [Factor; MAX_STAMPS + 2],
    factored: [bool; MAX_STAMPS + 2],
    newest: Stamp,
}

impl Windows {
    /// Empty windows (no stamps).
    pub fn new() -> Windows {
        Windows {
            sums: [Moments::default(); MAX_STAMPS + 2],
            span: [0; MAX_STAMPS + 1],
            points: [(0, 0.0); MAX_STAMPS + 1],
            depth: 0,
            base: 1.0,
            terms: 0,
            slopes: false,
            factors: [Factor::EMPTY; MAX_STAMPS + 2],
            factored: [false; MAX_STAMPS + 2],
            newest: Stamp::default(),
        }
    }

    /// One pass over the newest `depth` stamps of `history` (`offset` gives each its
    /// correction), factoring windows to `terms` terms (with the slope's variance factors
    /// if `slopes`) when asked; forgets every factor.
    pub fn fill<const N: usize>(
        &mut self,
        history: &StampHistory<N>,
        newest: &Stamp,
        (depth, terms, slopes): (usize, usize, bool),
        offset: &impl Fn(&Stamp) -> f64,
    ) {
        let depth = depth.min(history.len()).min(MAX_STAMPS + 1);
        let oldest = history
            .newest(depth.saturating_sub(1))
            .map_or(newest.t, |s| s.t);
        let base = newest.t.saturating_sub(oldest).max(1) as f64;
        self.depth = depth;
        self.base = base;
        self.terms = terms;
        self.slopes = slopes;
        self.newest = *newest;
        self.sums[0] = Moments::default();
        self.factored = [false; MAX_STAMPS + 2];
        for k in 0..depth {
            let Some(s) = history.newest(k) else {
                self.depth = k;
                break;
            };
            let s = Stamp {
                offset: offset(s),
                ..*s
            };
            let y = s.position_from(newest);
            self.span[k] = newest.t.saturating_sub(s.t);
            self.points[k] = (s.t, y);
            let mut m = self.sums[k];
            m.add(local_time(s.t, newest.t, base), y);
            self.sums[k + 1] = m;
        }
    }

    /// Stamps the windows can hold.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Ticks from the `k`-th newest stamp to the newest (`k < depth`).
    pub fn span(&self, k: usize) -> u64 {
        self.span[k]
    }

    /// The sums of the newest `n` stamps (`1 ≤ n ≤ depth`) in their own time scale (the
    /// window's span), and that scale.
    pub fn moments(&self, n: usize) -> (Moments, f64) {
        let scale = self.scale(n);
        (self.sums[n].scaled(self.base / scale), scale)
    }

    /// The time scale of the newest `n` stamps: their span, ticks (1 if none).
    fn scale(&self, n: usize) -> f64 {
        let span = self.span[n - 1];
        if span > 0 {
            span as f64
        } else {
            1.0
        }
    }

    /// The factored window of the newest `n` stamps and its time scale; `None` beyond the
    /// depth.
    pub fn factor(&mut self, n: usize) -> Option<(&Factor, f64)> {
        if n == 0 || n > self.depth {
            return None;
        }
        if !self.factored[n] {
            let (m, _) = self.moments(n);
            // n stamps determine at most n terms.
            self.factors[n].refactor(&m, self.terms.min(n));
            if self.slopes {
                self.factors[n].factor_slope();
            }
            self.factored[n] = true;
        }
        Some((&self.factors[n], self.scale(n)))
    }

    /// The fit of the newest `n` stamps at `order`, or at the highest lower order that is
    /// not degenerate; its residual is left at 0 (see [`residual`](Self::residual)).
    pub fn fit(&mut self, order: u8, n: usize) -> Option<PolyFit> {
        let newest = self.newest;
        let (f, scale) = self.factor(n)?;
        (0..=order).rev().find_map(|o| {
            f.solve(o)
                .map(|c| PolyFit::from_coeffs(c.c, o, n, &newest, scale))
        })
    }

    /// Sets `fit`'s residual from the stamps it was fitted through.
    pub fn residual(&self, fit: &mut PolyFit) {
        let n = usize::from(fit.stamps()).min(self.depth);
        fit.rms_residual(self.points[..n].iter().copied());
    }
}
