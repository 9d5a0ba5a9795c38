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

/// The newest stamp, as the guard needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LastEdge {
    /// Time stamp, ticks.
    pub t: u64,
    /// Position, counts.
    pub position: f64,
    /// Direction of the transition: +1 up, -1 down.
    pub direction: f64,
}

/// The guarded estimate: position, velocity, acceleration, and the flags raised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Guarded {
    pub x: f64,
    pub v: f64,
    pub a: f64,
    pub flags: Flags,
}

/// Applies the rules that keep an extrapolation honest, given the raw prediction, the
/// newest stamp, the stamp clock, and the predictor itself (`x_at(t)` in counts at tick `t`).
///
/// 1. The true position lies in the freeze count's cell: a position outside it is clamped.
/// 2. A prediction that left the cell crossed an edge at some time `t_x` after the newest
///    stamp, and the device saw no transition: the prediction is known to be wrong (the
///    shaft slowed or turned). The estimate relaxes linearly from that edge to the cell
///    centre, where the worst case is half a count, over as long again as the prediction
///    took to reach the edge (`t_x - t_last`); the velocity shrinks by the same factor.
/// 3. Since the newest stamp, `age` ago, the shaft has moved at most to the far edge of the
///    current cell: a faster extrapolated speed is impossible, so the velocity is bounded
///    by that distance over `age` (hostmot2's one count over the time since the last
///    transition, generalised to skip and delay mode) and decays to zero at standstill; the
///    position relaxes to the cell centre at the same rate.
pub(crate) fn guard(
    raw: RawPrediction,
    sample: &Sample,
    last: LastEdge,
    clock_hz: f64,
    x_at: impl Fn(u64) -> f64,
) -> Guarded {
    let centre = sample.count as f64;
    let (low, high) = (centre - 0.5, centre + 0.5);
    let age_ticks = sample.t.saturating_sub(last.t);
    let mut flags = Flags::NONE;
    let mut x = raw.x;
    let mut beta: f64 = 1.0;
    if !(low..=high).contains(&x) {
        let edge = if x > high { high } else { low };
        x = edge;
        flags |= Flags::CLAMPED;
        match crossing_time(&x_at, last.t, sample.t, edge) {
            Some(crossed) => {
                let predicted = crossed.saturating_sub(last.t) as f64;
                let overdue = sample.t.saturating_sub(crossed) as f64;
                // Linear to the centre over as long again as the prediction took to the edge.
                beta = if predicted > 0.0 {
                    (1.0 - overdue / predicted).max(0.0)
                } else {
                    0.0
                };
            }
            // Beyond the edge already at the newest stamp. Moving the stamp's way, the
            // least-squares fit only lags it: clamping is all it needs. Moving against it,
            // the fit contradicts the transition just seen (a reversal it cannot follow):
            // nothing is known but the cell.
            None if raw.v_ahead * last.direction < 0.0 => beta = 0.0,
            None => {}
        }
    }
    let reach = (centre - last.position).abs() + 0.5;
    let age_s = age_ticks as f64 / clock_hz;
    let bound = if age_s > 0.0 {
        reach / age_s
    } else {
        f64::INFINITY
    };
    let speed = raw.v_ahead.abs();
    if speed * beta > bound {
        beta = bound / speed;
    }
    if beta < 1.0 {
        flags |= Flags::VELOCITY_BOUNDED;
    }
    let x = centre + (x - centre) * beta;
    Guarded {
        x: x + beta * (raw.x_ahead - raw.x),
        v: raw.v_ahead * beta,
        a: raw.a_ahead * beta,
        flags,
    }
}

/// The tick in `(from, to]` at which `x_at` crosses `edge` outward, by bisection, given
/// that `x_at(to)` is beyond it; `None` when `x_at(from)` is beyond it already.
fn crossing_time(x_at: &impl Fn(u64) -> f64, from: u64, to: u64, edge: f64) -> Option<u64> {
    let beyond_upward = x_at(to) > edge;
    let beyond = |t: u64| (x_at(t) > edge) == beyond_upward;
    let (mut inside, mut outside) = (from, to);
    if beyond(inside) {
        return None;
    }
    // 64 halvings cover any u64 interval; stop when adjacent.
    for _ in 0..64 {
        if outside - inside <= 1 {
            break;
        }
        let mid = inside + (outside - inside) / 2;
        if beyond(mid) {
            outside = mid;
        } else {
            inside = mid;
        }
    }
    Some(outside)
}
