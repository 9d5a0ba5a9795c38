//! Least-squares polynomial through a window of stamps, well conditioned at any absolute
//! time and count.

use crate::moments::{Factor, Moments, MAX_TERMS};
use crate::Stamp;

/// The highest polynomial order supported.
pub const MAX_ORDER: u8 = 4;

/// A polynomial fitted through stamps, in a local, scaled time.
///
/// Time is taken relative to the newest stamp as an exact integer number of ticks and
/// scaled by a span of the history (the window's for [`PolyFit::fit`]; the estimator fits
/// every window in the span of all the stamps it holds), so the window's `u` lie in
/// `[-1, 0]`; positions are taken relative to the
/// newest stamp's, as integer count differences. So the normal equations hold small,
/// exact numbers whether the device clock has run for a millisecond or for 10^6 s and
/// whether the count is 10 or 2^40, and an exact fit passes through its stamps to
/// round-off (of the relative positions: the absolute ones are f64, whose spacing at
/// 2^40 counts is 1.2e-4 counts).
#[derive(Clone, Copy, Debug)]
pub struct PolyFit {
    coeffs: [f64; MAX_TERMS],
    order: u8,
    stamps: u8,
    t_newest: u64,
    x_newest: f64,
    scale: f64,
    residual: f64,
}

/// A fitted polynomial evaluated at one time: value and derivatives, per tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolyValue {
    /// Position, counts.
    pub x: f64,
    /// First derivative, counts per tick.
    pub dx: f64,
    /// Second derivative, counts per tick².
    pub ddx: f64,
}

impl PolyFit {
    /// Fits a polynomial of `order` through `window` (newest first), least squares.
    ///
    /// Returns `None` when the window holds fewer than `order + 1` stamps, spans no time,
    /// or is numerically degenerate; callers then try a lower order.
    pub fn fit(window: &[Stamp], order: u8) -> Option<PolyFit> {
        let newest = window.first()?;
        let oldest = window.last()?;
        let span = newest.t.checked_sub(oldest.t)?;
        let scale = if span > 0 { span as f64 } else { 1.0 };
        let mut m = Moments::default();
        for s in window {
            m.add(local_time(s.t, newest.t, scale), s.position_from(newest));
        }
        if order > MAX_ORDER || window.len() < usize::from(order) + 1 {
            return None;
        }
        let c = Factor::new(&m, usize::from(order) + 1).solve(order)?;
        let mut fit = PolyFit::from_coeffs(c.c, order, window.len(), newest, scale);
        fit.residual = fit.rms_residual(window.iter().map(|s| (s.t, s.position_from(newest))));
        Some(fit)
    }

    /// The fit of `order` with coefficients `coeffs` of `u = (t - newest.t) / scale`, for
    /// positions relative to `newest`'s, through `stamps` stamps. The residual is left at 0:
    /// see [`rms_residual`](Self::rms_residual).
    pub(crate) fn from_coeffs(
        coeffs: [f64; MAX_TERMS],
        order: u8,
        stamps: usize,
        newest: &Stamp,
        scale: f64,
    ) -> PolyFit {
        PolyFit {
            coeffs,
            order,
            stamps: stamps as u8,
            t_newest: newest.t,
            x_newest: newest.position(),
            scale,
            residual: 0.0,
        }
    }

    /// Root-mean-square distance of the points `(t, y)` (`y` relative to the newest stamp's
    /// position) from the polynomial, counts; stored as [`residual`](Self::residual).
    pub(crate) fn rms_residual(&mut self, points: impl Iterator<Item = (u64, f64)>) -> f64 {
        let (t_newest, scale) = (self.t_newest, self.scale);
        self.rms_residual_local(points.map(|(t, y)| (local_time(t, t_newest, scale), y)))
    }

    /// [`rms_residual`](Self::rms_residual) of points `(u, y)` given in the fit's local
    /// time `u` (`local_time(t, t_newest, scale)` of their ticks): the same sum.
    pub(crate) fn rms_residual_local(&mut self, points: impl Iterator<Item = (f64, f64)>) -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for (u, y) in points {
            let r = y - self.relative(u);
            sum += r * r;
            n += 1;
        }
        self.residual = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
        self.residual
    }

    /// The polynomial at local time `u`, relative to the newest stamp's position.
    fn relative(&self, u: f64) -> f64 {
        let mut x = 0.0;
        for k in (0..=usize::from(self.order)).rev() {
            x = x * u + self.coeffs[k];
        }
        x
    }

    /// Evaluates the polynomial and its first two derivatives at time `t` (ticks).
    pub fn eval(&self, t: u64) -> PolyValue {
        let u = local_time(t, self.t_newest, self.scale);
        let (mut x, mut dx, mut ddx) = (0.0, 0.0, 0.0);
        // Horner's scheme for the value and both derivatives at once.
        for k in (0..=usize::from(self.order)).rev() {
            ddx = ddx * u + 2.0 * dx;
            dx = dx * u + x;
            x = x * u + self.coeffs[k];
        }
        let h = self.scale;
        PolyValue { x: self.x_newest + x, dx: dx / h, ddx: ddx / (h * h) }
    }

    /// The order fitted.
    pub fn order(&self) -> u8 {
        self.order
    }

    /// The number of stamps fitted.
    pub fn stamps(&self) -> u8 {
        self.stamps
    }

    /// Root-mean-square distance of the stamps from the polynomial, counts.
    pub fn residual(&self) -> f64 {
        self.residual
    }

    /// Time of the newest stamp in the window, ticks.
    pub fn t_newest(&self) -> u64 {
        self.t_newest
    }
}

/// `(t - t_newest) / scale`, the difference taken exactly in integers (two's complement:
/// exact for any two times less than 2^63 ticks apart, 14,600 years at 20 MHz).
#[inline]
pub(crate) fn local_time(t: u64, t_newest: u64, scale: f64) -> f64 {
    t.wrapping_sub(t_newest) as i64 as f64 / scale
}
