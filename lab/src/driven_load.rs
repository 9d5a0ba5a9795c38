//! The driven load simulated over a recording: channel 1's transitions are the motor's
//! motion (a cubic Hermite curve through their times and positions, its slope the motor's
//! velocity), the load follows through [`DrivenLoad`]'s equation, and the twist at any
//! instant is the residual the load predicts.

use crate::data::Edges;
use crate::model::{hermite, DrivenLoad, LoadState, MotorAt};

/// The motor's motion through channel 1's transitions: a cubic Hermite curve, its slopes
/// the three-point derivative of neighbouring transitions (so that a reversal between two
/// crossings of one edge bulges beyond it, as the motor did).
#[derive(Clone)]
pub(crate) struct Motor<'a> {
    t: &'a [f64],
    x: &'a [f64],
    slope: Vec<f64>,
}

impl<'a> Motor<'a> {
    /// The motor through `t` (s, increasing) and `x` (counts).
    pub(crate) fn new(t: &'a [f64], x: &'a [f64]) -> Self {
        let n = t.len();
        let secant = |i: usize| {
            let dt = t[i + 1] - t[i];
            if dt > 0.0 {
                (x[i + 1] - x[i]) / dt
            } else {
                0.0
            }
        };
        let slope = (0..n)
            .map(|i| match (i, n) {
                (_, 0 | 1) => 0.0,
                (0, _) => secant(0),
                (i, n) if i == n - 1 => secant(n - 2),
                (i, _) => {
                    let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                    if h0 + h1 > 0.0 {
                        (h1 * secant(i - 1) + h0 * secant(i)) / (h0 + h1)
                    } else {
                        0.0
                    }
                }
            })
            .collect();
        Motor { t, x, slope }
    }

    /// The motor at `tau`, with `cursor` the interval last used (calls in time order).
    #[inline]
    pub(crate) fn at(&self, tau: f64, cursor: &mut usize) -> MotorAt {
        let (t, x) = (self.t, self.x);
        let n = t.len();
        if n == 0 {
            return MotorAt::default();
        }
        if tau <= t[0] {
            return MotorAt { position: x[0], velocity: 0.0 };
        }
        if tau >= t[n - 1] {
            return MotorAt { position: x[n - 1], velocity: 0.0 };
        }
        while *cursor + 2 < n && t[*cursor + 1] <= tau {
            *cursor += 1;
        }
        let i = *cursor;
        let h = t[i + 1] - t[i];
        if h <= 0.0 {
            return MotorAt { position: x[i + 1], velocity: self.slope[i + 1] };
        }
        let s = (tau - t[i]) / h;
        let at = |k: usize| MotorAt { position: x[k], velocity: self.slope[k] };
        hermite(s, h, at(i), at(i + 1))
    }
}

/// The twist (motor minus load, counts) and its rate (counts/s) at each of `queries` (s,
/// increasing), the load started at the motor's first transition and integrated with
/// `substeps` RK4 steps per `dt` seconds. `None` when the load runs away (an unstable
/// parameter set).
pub(crate) fn twist_at(
    motor: &Motor<'_>,
    p: &DrivenLoad,
    queries: &[f64],
    dt: f64,
    substeps: usize,
) -> Option<Vec<(f64, f64)>> {
    let h = dt / substeps.max(1) as f64;
    let mut out = Vec::with_capacity(queries.len());
    let Some(&first) = motor.t.first() else {
        return Some(vec![(0.0, 0.0); queries.len()]);
    };
    let mut cursor = 0usize;
    // From the first transition: before it the motor's path within its count is unknown.
    let mut tau = first;
    let mut m0 = motor.at(tau, &mut cursor);
    let mut s = p.start(m0);
    let limit = 1e12;
    for &q in queries {
        // Whole steps up to the query, then one partial step onto it (kept aside).
        while tau + h <= q {
            let mh = motor.at(tau + 0.5 * h, &mut cursor);
            let m1 = motor.at(tau + h, &mut cursor);
            s.step(p, [m0, mh, m1], h);
            tau += h;
            m0 = m1;
            if !(s.position.abs() < limit && s.velocity.abs() < limit) {
                return None;
            }
        }
        let part = q - tau;
        let mut at = s;
        let mq = if part > 0.0 {
            let mut c = cursor;
            let mh = motor.at(tau + 0.5 * part, &mut c);
            let mq = motor.at(q, &mut c);
            at.step(p, [m0, mh, mq], part);
            mq
        } else {
            m0
        };
        out.push(twist(&at, mq));
    }
    Some(out)
}

fn twist(s: &LoadState, m: MotorAt) -> (f64, f64) {
    s.twist(m)
}

/// The twist the driven load `p` predicts at every transition of `d` (counts), the servo
/// cycle `dt` seconds; `None` when the parameters make it run away.
pub(crate) fn predicted(d: &Edges, p: &DrivenLoad, dt: f64) -> Option<Vec<f64>> {
    let motor = Motor::new(&d.t, &d.position);
    let n = p.substeps(dt);
    twist_at(&motor, p, &d.t, dt, n).map(|v| v.into_iter().map(|(x, _)| x).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hermite curve passes through the points with the secant's slope on a line.
    #[test]
    fn the_motor_curve_passes_through_the_transitions() {
        let t = [0.0, 1.0, 2.5, 3.0];
        let x: Vec<f64> = t.iter().map(|t| 2.0 * t + 1.0).collect();
        let m = Motor::new(&t, &x);
        let mut c = 0;
        for tau in [0.5, 1.0, 2.0, 2.9] {
            let at = m.at(tau, &mut c);
            assert!((at.position - (2.0 * tau + 1.0)).abs() < 1e-12, "{tau}: {at:?}");
            assert!((at.velocity - 2.0).abs() < 1e-12, "{tau}: {at:?}");
        }
    }

    /// A rigid shaft (very stiff, damped, no gap) leaves no twist.
    #[test]
    fn a_stiff_damped_shaft_follows_the_motor() {
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|t| 100.0 * (3.0 * t).sin()).collect();
        let p = DrivenLoad {
            stiffness: 1e6,
            damping: 2e3,
            viscous: 0.0,
            coulomb: 0.0,
            coulomb_velocity: 1.0,
            torque: 0.0,
            gap: 0.0,
            start_twist: 0.0,
            start_rate: 0.0,
        };
        let m = Motor::new(&t, &x);
        let out = twist_at(&m, &p, &t[1000..], 1e-3, p.substeps(1e-3)).unwrap();
        // Quasi-static twist = acceleration / stiffness: at most 900 / 1e6 counts.
        assert!(out.iter().all(|(d, _)| d.abs() < 2e-3), "{:?}", &out[..5]);
    }
}
