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
    /// How far the prediction at the freeze time may be off, counts (0: trusted): from
    /// how well the predictor foresaw its recent stamps.
    pub uncertainty: f64,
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
///    took to reach the edge (`t_x - t_last`). The velocity shrinks by the same factor, but
///    only for the time the crossing is overdue beyond what the prediction's own
///    uncertainty explains (`uncertainty / speed`): a long window that lags a fast shaft by
///    a fraction of a count keeps its velocity.
/// 3. Since the newest stamp, `age` ago, the shaft has moved at most to the far edge of the
///    current cell: a faster extrapolated speed is impossible, so the velocity is bounded
///    by that distance over `age` (hostmot2's one count over the time since the last
///    transition, generalised to skip and delay mode) and decays to zero at standstill; the
///    position relaxes to the cell centre at the same rate.
/// 4. The truth lies within `uncertainty` of the prediction and within the cell: the
///    estimate is the middle of that interval, the point whose worst error is least. With
///    an uncertainty of a count or more that is the cell centre (the count's own half
///    count); with a small one it is the prediction, moved inward only near an edge.
///
/// The published position is always in the cell; `CLAMPED` says rule 1 or 4 moved it,
/// `VELOCITY_BOUNDED` that rule 2 or 3 shrank the velocity.
pub(crate) fn guard(
    raw: RawPrediction,
    sample: &Sample,
    last: LastEdge,
    clock_hz: f64,
    x_at: impl Fn(u64) -> f64,
) -> Guarded {
    let centre = sample.count as f64;
    let (low, high) = (centre - 0.5, centre + 0.5);
    let mut flags = Flags::NONE;
    let mut x = raw.x;
    let (mut beta, mut beta_v) = (1.0f64, 1.0f64);
    if !(low..=high).contains(&x) {
        let edge = if x > high { high } else { low };
        x = edge;
        flags |= Flags::CLAMPED;
        (beta, beta_v) = relaxation(&raw, last, sample.t, edge, &x_at);
    }
    let reach = (centre - last.position).abs() + 0.5;
    let age_s = sample.t.saturating_sub(last.t) as f64 / clock_hz;
    let bound = if age_s > 0.0 {
        reach / age_s
    } else {
        f64::INFINITY
    };
    let speed = raw.v_ahead.abs();
    if speed * beta > bound {
        beta = bound / speed;
    }
    if speed * beta_v > bound {
        beta_v = bound / speed;
    }
    if beta_v < 1.0 {
        flags |= Flags::VELOCITY_BOUNDED;
    }
    let relaxed = centre + (x - centre) * beta;
    let x = middle_of_plausible(relaxed, raw.uncertainty, low, high);
    if x != relaxed {
        flags |= Flags::CLAMPED;
    }
    Guarded {
        x: x + beta * (raw.x_ahead - raw.x),
        v: raw.v_ahead * beta_v,
        a: raw.a_ahead * beta_v,
        flags,
    }
}

/// Rule 2's factors `(position, velocity)` for a prediction beyond `edge` at `now`.
fn relaxation(
    raw: &RawPrediction,
    last: LastEdge,
    now: u64,
    edge: f64,
    x_at: &impl Fn(u64) -> f64,
) -> (f64, f64) {
    match crossing_time(x_at, last.t, now, edge) {
        Some(crossed) => {
            let predicted = crossed.saturating_sub(last.t) as f64;
            let overdue = now.saturating_sub(crossed) as f64;
            if predicted <= 0.0 {
                return (0.0, 0.0);
            }
            // How late the crossing may be by the prediction's own error, ticks.
            let speed_per_tick = (edge - x_at(last.t)).abs() / predicted;
            let slack = if speed_per_tick > 0.0 {
                raw.uncertainty / speed_per_tick
            } else {
                0.0
            };
            // Linear to the centre over as long again as the prediction took to the edge.
            let beta = (1.0 - overdue / predicted).max(0.0);
            let beta_v = (1.0 - (overdue - slack).max(0.0) / predicted).max(0.0);
            (beta, beta_v)
        }
        // At or beyond the edge already at the newest stamp. Moving the stamp's way, the
        // least-squares fit only lags it: clamping is all it needs. Moving against it, the
        // fit contradicts the transition just seen (a reversal it cannot follow): nothing
        // is known but the cell.
        None if raw.v_ahead * last.direction < 0.0 => (0.0, 0.0),
        None => (1.0, 1.0),
    }
}

/// The middle of `[x - u, x + u] ∩ [low, high]` (`x` in the cell).
fn middle_of_plausible(x: f64, u: f64, low: f64, high: f64) -> f64 {
    if u.is_nan() || u <= 0.0 {
        return x;
    }
    let a = (x - u).max(low);
    let b = (x + u).min(high);
    if a == x - u && b == x + u {
        x
    } else {
        0.5 * (a + b)
    }
}

/// A fit this close to an edge, counts, is at it: far below anything a position means, far
/// above round-off. It decides the tie of an exact fit through the newest stamp, which lies
/// on the cell edge it entered by: that is "at the edge already", never a crossing.
const AT_EDGE: f64 = 1e-6;

/// The tick in `(from, to]` at which `x_at` crosses `edge` outward, by bisection, given
/// that `x_at(to)` is beyond it; `None` when `x_at(from)` is at or beyond it already.
fn crossing_time(x_at: &impl Fn(u64) -> f64, from: u64, to: u64, edge: f64) -> Option<u64> {
    let outward = if x_at(to) > edge { 1.0 } else { -1.0 };
    if (x_at(from) - edge) * outward >= -AT_EDGE {
        return None;
    }
    let beyond = |t: u64| (x_at(t) - edge) * outward > 0.0;
    let (mut inside, mut outside) = (from, to);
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
