//! "Never worse than the count": what every extrapolating estimator does with its raw
//! prediction before it is published.

use crate::{Flags, Sample};

/// A raw extrapolation at the freeze time and at the prediction horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RawPrediction {
    /// Position at the freeze time, counts.
    pub x: f64,
    /// Position at freeze time + horizon, counts.
    pub x_ahead: f64,
    /// Velocity at freeze time + horizon, counts/s.
    pub v_ahead: f64,
    /// Acceleration at freeze time + horizon, counts/s².
    pub a_ahead: f64,
}

/// The guarded estimate: position, velocity, acceleration, and the flags raised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Guarded {
    pub x: f64,
    pub v: f64,
    pub a: f64,
    pub flags: Flags,
}

/// Applies the two rules that keep an extrapolation honest.
///
/// 1. The true position lies in the freeze count's cell: a position outside it is clamped.
/// 2. Since the newest stamp at `last_position`, `age_s` seconds ago, the shaft has moved at
///    most to the far edge of the current cell. A faster extrapolated speed is impossible,
///    so the velocity is bounded by that distance over `age_s` (hostmot2's one count over
///    the time since the last transition, generalised to skip and delay mode) and decays
///    to zero at standstill; the position relaxes to the cell centre at the same rate.
pub(crate) fn guard(
    raw: RawPrediction,
    sample: &Sample,
    last_position: f64,
    age_s: f64,
) -> Guarded {
    let centre = sample.count as f64;
    let mut flags = Flags::NONE;
    let mut x = raw.x;
    if !(centre - 0.5..=centre + 0.5).contains(&x) {
        x = x.clamp(centre - 0.5, centre + 0.5);
        flags |= Flags::CLAMPED;
    }
    let reach = (centre - last_position).abs() + 0.5;
    let bound = if age_s > 0.0 {
        reach / age_s
    } else {
        f64::INFINITY
    };
    let speed = raw.v_ahead.abs();
    let mut beta = 1.0;
    if speed > bound {
        beta = bound / speed;
        flags |= Flags::VELOCITY_BOUNDED;
        x = centre + (x - centre) * beta;
    }
    Guarded {
        x: x + beta * (raw.x_ahead - raw.x),
        v: raw.v_ahead * beta,
        a: raw.a_ahead * beta,
        flags,
    }
}
