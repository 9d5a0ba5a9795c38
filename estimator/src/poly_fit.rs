//! Least-squares polynomial through a window of stamps, well conditioned at any absolute
//! time.

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::Stamp;

/// The highest polynomial order supported.
pub const MAX_ORDER: u8 = 4;
const MAX_TERMS: usize = MAX_ORDER as usize + 1;

type Gram = SMatrix<f64, MAX_TERMS, MAX_TERMS>;
type Terms = SVector<f64, MAX_TERMS>;

/// A polynomial fitted through stamps, in a local, scaled time.
///
/// Time is taken relative to the newest stamp as an exact integer number of ticks, then
/// mapped affinely onto `τ ∈ [-1, 1]` over the window; positions are taken relative to the
/// newest stamp's. So the normal equations stay well conditioned whether the device clock
/// has run for a millisecond or for 10^6 s, and an exact fit passes through its stamps to
/// round-off.
#[derive(Clone, Copy, Debug)]
pub struct PolyFit {
    coeffs: [f64; MAX_TERMS],
    order: u8,
    stamps: u8,
    t_newest: u64,
    x_newest: f64,
    half_span: f64,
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
        let terms = usize::from(order) + 1;
        if order > MAX_ORDER || window.len() < terms || window.is_empty() {
            return None;
        }
        let t_newest = window[0].t;
        let x_newest = window[0].position();
        let oldest = window[window.len() - 1].t;
        let span = t_newest.checked_sub(oldest)? as f64;
        if span <= 0.0 && order > 0 {
            return None;
        }
        let half_span = if span > 0.0 { span / 2.0 } else { 1.0 };
        let mut fit = PolyFit {
            coeffs: [0.0; MAX_TERMS],
            order,
            stamps: window.len() as u8,
            t_newest,
            x_newest,
            half_span,
            residual: 0.0,
        };
        fit.coeffs = fit.solve(window, terms)?;
        fit.residual = fit.rms_residual(window);
        Some(fit)
    }

    fn solve(&self, window: &[Stamp], terms: usize) -> Option<[f64; MAX_TERMS]> {
        let (gram, rhs) = self.normal_equations(window, terms);
        let chol = Cholesky::new(gram)?;
        let mut c = chol.solve(&rhs);
        // One step of iterative refinement recovers what forming the normal equations lost.
        let (_, residual_rhs) = self.normal_equations_of_residual(window, terms, &c);
        c += chol.solve(&residual_rhs);
        let mut out = [0.0; MAX_TERMS];
        for (k, o) in out.iter_mut().enumerate().take(terms) {
            *o = c[k];
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    fn normal_equations(&self, window: &[Stamp], terms: usize) -> (Gram, Terms) {
        let mut gram = Gram::zeros();
        let mut rhs = Terms::zeros();
        for s in window {
            let powers = self.powers(self.tau(s.t));
            let y = s.position() - self.x_newest;
            for i in 0..terms {
                rhs[i] += powers[i] * y;
                for j in 0..terms {
                    gram[(i, j)] += powers[i] * powers[j];
                }
            }
        }
        // Unused terms get an identity block, so one fixed-size solve serves every order.
        for k in terms..MAX_TERMS {
            gram[(k, k)] = 1.0;
        }
        (gram, rhs)
    }

    fn normal_equations_of_residual(
        &self,
        window: &[Stamp],
        terms: usize,
        c: &Terms,
    ) -> (Gram, Terms) {
        let mut rhs = Terms::zeros();
        for s in window {
            let powers = self.powers(self.tau(s.t));
            let mut model = 0.0;
            for k in 0..terms {
                model += c[k] * powers[k];
            }
            let r = (s.position() - self.x_newest) - model;
            for i in 0..terms {
                rhs[i] += powers[i] * r;
            }
        }
        (Gram::zeros(), rhs)
    }

    fn tau(&self, t: u64) -> f64 {
        let dt = (i128::from(t) - i128::from(self.t_newest)) as f64;
        (dt + self.half_span) / self.half_span
    }

    fn powers(&self, tau: f64) -> [f64; MAX_TERMS] {
        let mut p = [1.0; MAX_TERMS];
        for k in 1..MAX_TERMS {
            p[k] = p[k - 1] * tau;
        }
        p
    }

    fn rms_residual(&self, window: &[Stamp]) -> f64 {
        let sum: f64 = window
            .iter()
            .map(|s| {
                let r = s.position() - self.eval(s.t).x;
                r * r
            })
            .sum();
        (sum / window.len() as f64).sqrt()
    }

    /// Evaluates the polynomial and its first two derivatives at time `t` (ticks).
    pub fn eval(&self, t: u64) -> PolyValue {
        let tau = self.tau(t);
        let (mut x, mut dx, mut ddx) = (0.0, 0.0, 0.0);
        // Horner's scheme for the value and both derivatives at once.
        for k in (0..=usize::from(self.order)).rev() {
            ddx = ddx * tau + 2.0 * dx;
            dx = dx * tau + x;
            x = x * tau + self.coeffs[k];
        }
        let h = self.half_span;
        PolyValue {
            x: self.x_newest + x,
            dx: dx / h,
            ddx: ddx / (h * h),
        }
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
