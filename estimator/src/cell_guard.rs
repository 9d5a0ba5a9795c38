//! "Never worse than the count": what every extrapolating estimator does with its raw
//! prediction before it is published.

use crate::cell_posterior::{self, Spread};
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
    /// The prediction's spread, if known: then rule 4 publishes the posterior position of
    /// [`cell_posterior::position`] instead of the middle of the plausible interval.
    pub spread: Option<Spread>,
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
///    shaft slowed or turned). That includes a fit that foresaw a reversal inside the cell
///    and comes back out through the edge it entered by, whichever way it then moves; one that
///    never went in lags the stamp (moving its way: clamped) or contradicts it (the centre at rest). The estimate relaxes linearly from that edge to the cell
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
///    Given the prediction's spread (the adaptive estimator), the posterior position of
///    [`cell_posterior::position`] instead: the mean given the prediction and the count,
///    kept where it is worse than the count by more than 0.05 counts with a chance of at
///    most 0.1 %.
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
    // Rule 1: into the cell (a NaN to its lower edge, as no comparison holds for it).
    let x = raw.x.max(low).min(high);
    let (mut beta, mut beta_v) = (1.0f64, 1.0f64);
    if x != raw.x {
        flags |= Flags::CLAMPED;
        (beta, beta_v) = relaxation(&raw, last, sample.t, x, &x_at);
    }
    // Rule 3: at most `reach` counts in `age_s` (at age 0, `reach / 0` is +inf: no bound).
    let reach = (centre - last.position).abs() + 0.5;
    let age_s = sample.t.saturating_sub(last.t) as f64 / clock_hz;
    let bound = reach / age_s;
    let speed = raw.v_ahead.abs();
    beta = beta.min(bound / speed);
    beta_v = beta_v.min(bound / speed);
    if beta_v < 1.0 {
        flags |= Flags::VELOCITY_BOUNDED;
    }
    let relaxed = centre + (x - centre) * beta;
    let x = match raw.spread {
        Some(spread) => cell_posterior::position(relaxed, spread, low, high, centre),
        None => middle_of_plausible(relaxed, raw.uncertainty, low, high),
    };
    if (x - relaxed).abs() > MOVED {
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
    if let Some(crossed) = crossing_time(x_at, last.t, now, edge) {
        return overdue_factors(raw, last, now, edge, crossed, x_at);
    }
    // At or beyond the edge already at the newest stamp. A fit that foresaw a reversal
    // inside the cell (it went in, turned, and is now overdue at the edge it entered by) is
    // like any other crossing, whichever way it moves at the freeze. A fit that never went
    // in is at or beyond the edge at its turn, and has no crossing after it.
    let turned_back = turning_time(x_at, last.t, now, last.direction)
        .and_then(|turn| crossing_time(x_at, turn, now, edge));
    if let Some(crossed) = turned_back {
        return overdue_factors(raw, last, now, edge, crossed, x_at);
    }
    // It never went in. Moving the stamp's way, the least-squares fit only lags it:
    // clamping is all it needs. Moving against it, it contradicts the transition just seen,
    // and nothing is known but the cell.
    if raw.v_ahead * last.direction >= 0.0 {
        (1.0, 1.0)
    } else {
        (0.0, 0.0)
    }
}

/// Rule 2's linear relaxation for a prediction that crossed `edge` at `crossed`.
fn overdue_factors(
    raw: &RawPrediction,
    last: LastEdge,
    now: u64,
    edge: f64,
    crossed: u64,
    x_at: &impl Fn(u64) -> f64,
) -> (f64, f64) {
    let predicted = crossed.saturating_sub(last.t) as f64;
    let overdue = now.saturating_sub(crossed) as f64;
    if predicted <= 0.0 {
        return (0.0, 0.0);
    }
    // How late the crossing may be by the prediction's own error, ticks.
    let speed_per_tick = (edge - x_at(last.t)).abs() / predicted;
    let slack = if speed_per_tick > 0.0 { raw.uncertainty / speed_per_tick } else { 0.0 };
    // Linear to the centre over as long again as the prediction took to the edge.
    let beta = (1.0 - overdue / predicted).max(0.0);
    let beta_v = (1.0 - (overdue - slack).max(0.0) / predicted).max(0.0);
    (beta, beta_v)
}

/// The tick in `(from, to]` at which `x_at` stops moving the way `direction` says (its
/// deepest point into the cell after a stamp in that direction), by bisection on the
/// sign of its one-tick step (a step of exactly 0.0 is not onward: a fit at rest has
/// stopped); `None` if it does not move that way at `from`. A fit that
/// turns twice (back, then the stamp's way again before `to`) has its first turn found
/// whenever a halving lands between the two; one the halvings miss gives `to`, after which
/// no crossing is found.
fn turning_time(x_at: &impl Fn(u64) -> f64, from: u64, to: u64, direction: f64) -> Option<u64> {
    let onward = |t: u64| (x_at(t.saturating_add(1)) - x_at(t)) * direction > 0.0;
    if to <= from || !onward(from) {
        return None;
    }
    Some(first_tick_where(from, to, |t| !onward(t)))
}

/// The first tick in `(from, to]` at which `holds` becomes true, by bisection, given that it
/// is false at `from` and true at `to`; 64 halvings cover any `u64` interval. A predicate
/// that changes more than once has one of its changes found.
fn first_tick_where(from: u64, to: u64, holds: impl Fn(u64) -> bool) -> u64 {
    let (mut before, mut at) = (from, to);
    for _ in 0..64 {
        if at - before <= 1 {
            break;
        }
        let mid = before + (at - before) / 2;
        if holds(mid) {
            at = mid;
        } else {
            before = mid;
        }
    }
    at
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

/// A move of the position of at most this, counts, is not a clamp: the posterior's tail moves
/// a prediction several spreads inside the cell by less than a count's f64 spacing at some
/// counts and not at others, and the flag must not depend on where the shaft counts.
const MOVED: f64 = 1e-9;

/// A fit this close to an edge, counts, is at it: far below anything a position means, far
/// above round-off. It decides the tie of an exact fit through the newest stamp, which lies
/// on the cell edge it entered by: that is "at the edge already", never a crossing.
const AT_EDGE: f64 = 1e-6;

/// The tick in `(from, to]` at which `x_at` crosses `edge` outward, by bisection, given
/// that `x_at(to)` is beyond it; `None` when `x_at(from)` is at or beyond it already. That
/// is the first tick at or beyond the edge: the crossing's time rounded up to a tick, so a
/// fit exactly on the edge at a tick crosses at that tick.
fn crossing_time(x_at: &impl Fn(u64) -> f64, from: u64, to: u64, edge: f64) -> Option<u64> {
    let outward = if x_at(to) > edge { 1.0 } else { -1.0 };
    if (x_at(from) - edge) * outward >= -AT_EDGE {
        return None;
    }
    Some(first_tick_where(from, to, |t| (x_at(t) - edge) * outward >= 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HZ: f64 = 20e6;

    /// A shaft that entered count 10 upward at tick 1000 (edge 9.5), frozen at `now`.
    fn case(now: u64) -> (Sample, LastEdge) {
        let sample = Sample::at_freeze(now, 10);
        let last = LastEdge { t: 1000, position: 9.5, direction: 1.0 };
        (sample, last)
    }

    /// A straight-line predictor from the edge at `speed` counts/s.
    fn line(speed: f64) -> impl Fn(u64) -> f64 {
        move |t: u64| 9.5 + speed * (t as f64 - 1000.0) / HZ
    }

    fn raw(x: f64, v: f64, a: f64, uncertainty: f64) -> RawPrediction {
        RawPrediction { x, x_ahead: x, v_ahead: v, a_ahead: a, uncertainty, spread: None }
    }

    #[test]
    fn inside_the_cell_and_not_too_fast_nothing_changes() {
        // 10,000 counts/s, 500 ticks after the edge: 0.25 counts in.
        let (s, last) = case(1500);
        let g = guard(raw(9.75, 1e4, 3e5, 0.0), &s, last, HZ, line(1e4));
        assert_eq!(g.flags, Flags::NONE);
        assert_eq!((g.x, g.v, g.a), (9.75, 1e4, 3e5));
    }

    #[test]
    fn rule_1_and_2_a_prediction_past_the_edge_relaxes_to_the_centre() {
        // At 10,000 counts/s the edge at 10.5 is due 2000 ticks after the stamp; frozen
        // 1000 ticks after that (half as long again), the prediction is at 10.75.
        let (s, last) = case(4000);
        let g = guard(raw(10.75, 1e4, 2e5, 0.0), &s, last, HZ, line(1e4));
        assert!(g.flags.contains(Flags::CLAMPED));
        assert!(g.flags.contains(Flags::VELOCITY_BOUNDED));
        // Halfway from the edge to the centre, velocity and acceleration halved.
        assert!((g.x - 10.25).abs() < 1e-3, "x {}", g.x);
        assert!((g.v - 5e3).abs() < 10.0, "v {}", g.v);
        assert!((g.a - 1e5).abs() < 200.0, "a {}", g.a);
        // Twice as long overdue: at the centre, at rest.
        let (s, last) = case(7000);
        let g = guard(raw(11.5, 1e4, 2e5, 0.0), &s, last, HZ, line(1e4));
        assert_eq!((g.x, g.v, g.a), (10.0, 0.0, 0.0));
    }

    #[test]
    fn rule_2_keeps_the_velocity_of_a_crossing_late_within_its_uncertainty() {
        // Overdue by 1000 ticks = 0.5 counts at the prediction's speed. Without an
        // uncertainty the velocity halves (5000); an uncertainty of 0.6 counts explains the
        // delay, so only rule 3 bounds it: one count over 3000 ticks, 6667 counts/s.
        let (s, last) = case(4000);
        let g = guard(raw(10.75, 1e4, 0.0, 0.6), &s, last, HZ, line(1e4));
        assert!(g.flags.contains(Flags::CLAMPED | Flags::VELOCITY_BOUNDED));
        assert!((g.v - 1e4 / 1.5).abs() < 1e-6, "v {}", g.v);
        let g = guard(raw(10.75, 1e4, 0.0, 0.0), &s, last, HZ, line(1e4));
        assert!((g.v - 5e3).abs() < 10.0, "v {}", g.v);
    }

    #[test]
    fn rule_2_the_velocity_shrinks_for_the_delay_beyond_what_the_uncertainty_explains() {
        // Overdue by 1000 ticks at 10,000 counts/s; an uncertainty of 0.1 counts explains
        // 200 of them: the velocity shrinks by 800 / 2000 to 6000 counts/s (under rule 3's
        // 6667), the position by the whole 1000 / 2000.
        let (s, last) = case(4000);
        let g = guard(raw(10.75, 1e4, 0.0, 0.1), &s, last, HZ, line(1e4));
        assert!((g.v - 6e3).abs() < 10.0, "v {}", g.v);
        assert!((g.x - 10.25).abs() < 1e-3, "x {}", g.x);
    }

    #[test]
    fn rule_3_bounds_the_speed_by_the_far_edge_over_the_age() {
        // 5 ms after the edge: at most one count in 5 ms, 200 counts/s.
        let (s, last) = case(1000 + 100_000);
        let g = guard(raw(10.2, 1e3, 0.0, 0.0), &s, last, HZ, line(0.0));
        assert!(g.flags.contains(Flags::VELOCITY_BOUNDED));
        assert!(!g.flags.contains(Flags::CLAMPED));
        assert!((g.v - 200.0).abs() < 1e-9, "v {}", g.v);
        // The position relaxes toward the centre by the same factor 0.2.
        assert!((g.x - 10.04).abs() < 1e-9, "x {}", g.x);
    }

    #[test]
    fn rule_4_the_middle_of_what_the_uncertainty_leaves() {
        let (s, last) = case(1500);
        // An uncertainty of a count: nothing but the cell, the centre.
        let g = guard(raw(10.3, 1e4, 0.0, 1.0), &s, last, HZ, line(1e4));
        assert_eq!(g.x, 10.0);
        assert!(g.flags.contains(Flags::CLAMPED));
        // 0.3 near the upper edge: [10.1, 10.5], middle 10.3 - (0.1 / 2).
        let g = guard(raw(10.4, 1e4, 0.0, 0.3), &s, last, HZ, line(1e4));
        assert!((g.x - 10.3).abs() < 1e-12, "x {}", g.x);
        // 0.3 near the lower edge: [9.5, 9.9], middle 9.7.
        let g = guard(raw(9.6, 1e4, 0.0, 0.3), &s, last, HZ, line(1e4));
        assert!((g.x - 9.7).abs() < 1e-12, "x {}", g.x);
        assert!(g.flags.contains(Flags::CLAMPED));
        // Far from both edges nothing moves and no flag is raised.
        let g = guard(raw(10.0, 1e4, 0.0, 0.3), &s, last, HZ, line(1e4));
        assert_eq!((g.x, g.flags), (10.0, Flags::NONE));
        // An uncertainty that is not a number says nothing: the prediction stands, as with 0.
        let g = guard(raw(10.4, 1e4, 0.0, f64::NAN), &s, last, HZ, line(1e4));
        assert_eq!((g.x, g.flags), (10.4, Flags::NONE));
    }

    #[test]
    fn the_tie_at_the_entry_edge_is_decided_by_the_motion_not_by_round_off() {
        // An exact fit through the newest stamp (at the lower edge 9.5) predicts below it:
        // whether it is 1e-12 inside or outside at the stamp must not matter.
        let (s, last) = case(3000);
        for at_stamp in [9.5 - 1e-12, 9.5, 9.5 + 1e-12] {
            // Moving the stamp's way (up) but lagging below: clamped to the edge only.
            let lagging = move |t: u64| at_stamp - 0.1 * (t as f64 - 1000.0) / 2000.0;
            let g = guard(raw(9.4, 1e3, 0.0, 0.0), &s, last, HZ, lagging);
            assert_eq!(g.x, 9.5, "at {at_stamp}");
            assert_eq!(g.v, 1e3, "at {at_stamp}");
            // Moving against it (a reversal the fit cannot follow): the centre, at rest.
            let g = guard(raw(9.4, -1e3, 0.0, 0.0), &s, last, HZ, lagging);
            assert_eq!((g.x, g.v), (10.0, 0.0), "at {at_stamp}");
        }
    }

    #[test]
    fn rule_2_a_foreseen_reversal_back_out_of_the_entry_edge_relaxes_like_a_crossing() {
        // Entered count 10 upward at 9.5; the fit foresees the shaft turning inside the
        // cell (deepest at tick 3000, 0.2 in) and back out through 9.5 at tick 5000. Frozen
        // at 6000, 1000 ticks overdue of 4000 predicted: a quarter of the way from the edge
        // to the centre, velocity (downward) three quarters, not the centre at rest.
        let (s, last) = case(6000);
        let turning = |t: u64| 9.7 - 0.2 * ((t as f64 - 3000.0) / 2000.0).powi(2);
        let g = guard(raw(turning(6000), -1e3, 0.0, 0.0), &s, last, HZ, turning);
        assert!(g.flags.contains(Flags::CLAMPED | Flags::VELOCITY_BOUNDED));
        assert!((g.x - 9.625).abs() < 1e-3, "x {}", g.x);
        assert!((g.v + 750.0).abs() < 1.0, "v {}", g.v);
        // A fit that never went in contradicts the stamp: the centre, at rest.
        let never_in = |t: u64| 9.5 - 0.1 * (t as f64 - 1000.0) / 2000.0;
        let g = guard(raw(never_in(6000), -1e3, 0.0, 0.0), &s, last, HZ, never_in);
        assert_eq!((g.x, g.v), (10.0, 0.0));
    }

    #[test]
    fn rule_2_a_reversal_back_out_of_the_entry_edge_counts_though_the_fit_turns_again() {
        // A cubic through the stamp at 9.5 (tick 1000, upward): in to 9.615 (tau 0.42),
        // back out through 9.5 at tick 3000 (tau 1), down to 9.385 and up again, below the
        // edge at the freeze (tick 4600, tau 1.8), where it moves the stamp's way. The
        // velocity (another fit's) points down. The fit went in, so the crossing at 3000
        // is overdue by 1600 of 2000 ticks: a fifth of the way from the edge to the centre,
        // a fifth of the velocity; not the centre at rest of a fit that never went in.
        let (s, last) = case(4600);
        let tau = |t: u64| (t as f64 - 1000.0) / 2000.0;
        let cubic = move |t: u64| 9.5 + 0.3 * tau(t) * (tau(t) - 1.0) * (tau(t) - 2.0);
        let g = guard(raw(cubic(4600), -1e3, 0.0, 0.0), &s, last, HZ, cubic);
        assert!(g.flags.contains(Flags::CLAMPED | Flags::VELOCITY_BOUNDED));
        assert!((g.x - 9.9).abs() < 1e-3, "x {}", g.x);
        assert!((g.v + 200.0).abs() < 1.0, "v {}", g.v);
    }

    #[test]
    fn rule_2_a_reversal_back_out_of_the_entry_edge_counts_though_it_moves_the_stamps_way() {
        // The cubic above, with its own velocity at the freeze: up, the stamp's way (it turns
        // again below the edge). It went in and came back out through 9.5 at tick 3000,
        // overdue by 1600 of 2000 ticks: a fifth of the way from the edge to the centre, a
        // fifth of the velocity, as when the velocity points down; not clamped to the edge
        // with its velocity kept, as for a least-squares fit that only lags the stamp.
        let (s, last) = case(4600);
        let tau = |t: u64| (t as f64 - 1000.0) / 2000.0;
        let cubic = move |t: u64| 9.5 + 0.3 * tau(t) * (tau(t) - 1.0) * (tau(t) - 2.0);
        assert!(cubic(4601) > cubic(4600));
        let g = guard(raw(cubic(4600), 1e3, 0.0, 0.0), &s, last, HZ, cubic);
        assert!(g.flags.contains(Flags::CLAMPED | Flags::VELOCITY_BOUNDED));
        assert!((g.x - 9.9).abs() < 1e-3, "x {}", g.x);
        assert!((g.v - 200.0).abs() < 1.0, "v {}", g.v);
    }

    #[test]
    fn rule_2_a_fit_that_first_moves_against_the_stamp_contradicts_it_whatever_follows() {
        // A cubic through the stamp at 9.5 (tick 1000, upward) that moves down from it, then
        // up into the cell through 9.5 at tick 3000 and back out at 5000, frozen at 6000
        // (tau 2.5) below the edge, moving down. It contradicts the transition just seen,
        // so nothing is known but the cell: the centre at rest, not a relaxation from the
        // crossing at 5000 (a quarter overdue: 9.625, as a fit that went in would give).
        let (s, last) = case(6000);
        let tau = |t: u64| (t as f64 - 1000.0) / 2000.0;
        let cubic = move |t: u64| 9.5 - 0.3 * tau(t) * (tau(t) - 1.0) * (tau(t) - 2.0);
        let g = guard(raw(cubic(6000), -1e3, 0.0, 0.0), &s, last, HZ, cubic);
        assert_eq!((g.x, g.v), (10.0, 0.0));
    }

    #[test]
    fn rule_2_a_foreseen_reversal_is_found_at_any_absolute_time() {
        // The reversal above after the device clock ran 14 hours (10^12 ticks): the turn and
        // the crossing are found by their tick differences, whatever the ticks' size.
        const T0: u64 = 1_000_000_000_000;
        let sample = Sample::at_freeze(T0 + 6000, 10);
        let last = LastEdge { t: T0 + 1000, position: 9.5, direction: 1.0 };
        let turning = |t: u64| 9.7 - 0.2 * ((t - T0) as f64 / 2000.0 - 1.5).powi(2);
        let g = guard(raw(turning(T0 + 6000), -1e3, 0.0, 0.0), &sample, last, HZ, turning);
        assert!((g.x - 9.625).abs() < 1e-3, "x {}", g.x);
        assert!((g.v + 750.0).abs() < 1.0, "v {}", g.v);
    }

    #[test]
    fn crossing_time_finds_the_tick() {
        // 10,000 counts/s from 9.5 at tick 1000: 10.5 at tick 3000 exactly.
        let t = crossing_time(&line(1e4), 1000, 9000, 10.5).unwrap();
        assert!((2999..=3001).contains(&t), "{t}");
        assert_eq!(crossing_time(&line(1e4), 1000, 9000, 9.5), None);
    }

    #[test]
    fn rule_4_an_uncertainty_inside_the_cell_leaves_the_prediction_to_the_bit() {
        // Count 8's cell straddles a power of two: x - u lies below 8, x + u above, and the
        // middle of the two, rounded in their binades, is not x (it is one ulp above). The
        // interval lies inside the cell, so the prediction stands, exactly.
        let sample = Sample::at_freeze(1500, 8);
        let last = LastEdge { t: 1000, position: 7.5, direction: 1.0 };
        let (x, u) = (7.93693880591498, 0.08637689441820849);
        assert_ne!(0.5 * ((x - u) + (x + u)), x);
        let g = guard(raw(x, 1e3, 0.0, u), &sample, last, HZ, |_| x);
        assert_eq!((g.x, g.flags), (x, Flags::NONE));
    }

    #[test]
    fn rule_4_a_move_of_exactly_moved_is_no_clamp_and_one_beyond_it_is() {
        // In count 0's cell, at rest, an uncertainty reaching past the lower edge: the middle
        // of what it leaves moves the prediction by exactly MOVED (1e-9 as f64 is an odd
        // multiple of 2^-82, so only positions within 2^-29 of 0 can differ by it exactly).
        // That is no clamp; 1e-9 more uncertainty moves it by 1.0009e-9, a clamp.
        let sample = Sample::at_freeze(3000, 0);
        let last = LastEdge { t: 1000, position: -0.5, direction: 1.0 };
        let x = f64::from_bits(0xbe11_320b_f026_d695); // -1.0009e-9
        let u = f64::from_bits(0x3fe0_0000_0089_505f); // 0.5 + 1e-9
        let g = guard(raw(x, 0.0, 0.0, u), &sample, last, HZ, |_| x);
        assert_eq!((g.x - x).abs(), MOVED, "x {}", g.x);
        assert_eq!(g.flags, Flags::NONE);
        let g = guard(raw(x, 0.0, 0.0, u + 1e-9), &sample, last, HZ, |_| x);
        assert!((g.x - x).abs() > MOVED, "x {}", g.x);
        assert_eq!(g.flags, Flags::CLAMPED);
    }

    #[test]
    fn crossing_time_of_a_fit_exactly_at_the_edge_at_a_tick_is_that_tick() {
        // One count per 2048 ticks from 9.5 at tick 1000 (exact in f64): at 10.5 exactly at
        // tick 3048. The crossing is the first tick at or beyond the edge (its time rounded
        // up to a tick, as for a crossing between two ticks), not one tick later.
        let exact = |t: u64| 9.5 + (t as f64 - 1000.0) / 2048.0;
        assert_eq!(exact(3048), 10.5);
        assert_eq!(crossing_time(&exact, 1000, 9000, 10.5), Some(3048));
        // Between ticks 3048 and 3049: the later one.
        let between = |t: u64| 9.5 + (t as f64 - 1000.0) / 2048.5;
        assert_eq!(crossing_time(&between, 1000, 9000, 10.5), Some(3049));
        // Downward through 9.5 exactly at tick 3048, from 10.5 at tick 1000.
        let down = |t: u64| 10.5 - (t as f64 - 1000.0) / 2048.0;
        assert_eq!(crossing_time(&down, 1000, 9000, 9.5), Some(3048));
    }

    #[test]
    fn turning_time_of_a_fit_that_comes_to_rest_is_where_it_stops() {
        // Up one count per 2048 ticks from the stamp at tick 1000, then flat from tick 1512
        // on (every later one-tick step exactly 0.0): the fit stops moving the stamp's way
        // at 1512, however long it then stays at rest, and a step of 0.0 is not onward.
        let resting = |t: u64| 9.5 + (t.min(1512) as f64 - 1000.0) / 2048.0;
        assert_eq!(resting(1600) - resting(1599), 0.0);
        assert_eq!(turning_time(&resting, 1000, 9000, 1.0), Some(1512));
        // Mirrored: down from 10.5 after a downward stamp.
        let down = |t: u64| 10.5 - (t.min(1512) as f64 - 1000.0) / 2048.0;
        assert_eq!(turning_time(&down, 1000, 9000, -1.0), Some(1512));
        // At rest from the stamp on: it does not move the stamp's way at all.
        assert_eq!(turning_time(&|_| 9.5, 1000, 9000, 1.0), None);
    }
}
