//! The play's edges searched for: the dead zone `dz(twist) = twist − clamp(twist, lower,
//! upper)` is not linear in its edges, so they are searched while everything else is solved
//! linearly for each pair (the alternation of [`crate::shaft_identification`]): every pair
//! of a grid, then each edge alone, both together and both apart over the grid's offsets,
//! each scan's best local minima refined by golden section between their neighbours.
//!
//! The grid is the caller's: the twist's quantiles and equal steps. A stiff contact holds
//! the twist within a few thousandths of a count beyond each edge for most of the time, so
//! the cost's valley is narrower than any affordable equal step (on the backlash recordings
//! 24 equal steps of 0.14 counts settled on a gap 11 % short) and lies just inside the
//! quantiles' cluster (on the hysteresis recordings a zoom from the best pair of the grid
//! settled on a gap 22 % short, at a higher cost than the true edges'): the golden section
//! between neighbouring grid points finds it.

/// Points of each half of the caller's grid (quantiles, equal steps).
pub(crate) const GRID: usize = 32;
/// Rounds of the edge-by-edge refinement.
const ROUNDS: usize = 2;
/// Local minima of each edge's scan refined.
const MINIMA: usize = 3;
/// Golden-section steps per refinement.
const GOLDEN: usize = 30;

/// A pair of edges and its cost.
type Best = ((f64, f64), f64);

/// The pair of edges `(lower, upper)`, `lower ≤ upper`, from `grid` (increasing) and pairs
/// about `centre`, refined, for which `cost` is least, with that cost; `None` when the grid
/// spans nothing or no pair has a finite cost.
pub(crate) fn search(
    grid: &[f64],
    centre: Option<f64>,
    cost: &mut dyn FnMut(f64, f64) -> Option<f64>,
) -> Option<Best> {
    let (Some(&from), Some(&to)) = (grid.first(), grid.last()) else { return None };
    if from.is_nan() || to.is_nan() || to <= from {
        return None;
    }
    let mut eval = |lo: f64, hi: f64| {
        if lo > hi {
            return f64::INFINITY;
        }
        cost(lo, hi).filter(|c| c.is_finite()).unwrap_or(f64::INFINITY)
    };
    let mut best: Best = ((from, from), f64::INFINITY);
    for (i, &lo) in grid.iter().enumerate() {
        for &hi in &grid[i..] {
            let c = eval(lo, hi);
            if c < best.1 {
                best = ((lo, hi), c);
            }
        }
    }
    // Pairs about `centre` (the twist's zero of a shaft without play): a friction-held
    // load's valley is narrower across the centre than any step of the grid.
    if let Some(c) = centre.filter(|c| c.is_finite()) {
        for w in grid.iter().map(|g| (g - c).abs()) {
            let cost = eval(c - w, c + w);
            if cost < best.1 {
                best = ((c - w, c + w), cost);
            }
        }
    }
    if !best.1.is_finite() {
        return None;
    }
    for _ in 0..ROUNDS {
        for (dl, dh) in DIRECTIONS {
            let ((lo, hi), _) = best;
            // Offsets that put the moving edge (the lower one where it moves) on each grid point.
            let base = if dl != 0.0 { lo } else { hi };
            let offsets: Vec<f64> = grid.iter().map(|g| g - base).collect();
            let mut at = |x: f64| eval(lo + dl * x, hi + dh * x);
            let scan: Vec<f64> = offsets.iter().map(|&x| at(x)).collect();
            for (x, c) in refine_edge(&offsets, &scan, &mut at) {
                if c < best.1 {
                    best = ((lo + dl * x, hi + dh * x), c);
                }
            }
        }
    }
    Some(best)
}

/// The directions of the refinement: each edge alone, both together (the play's centre,
/// the twist's zero) and both apart (its width): a friction-held load's valley runs along
/// the width ([`widest`]), narrow across it.
const DIRECTIONS: [(f64, f64); 4] = [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (-1.0, 1.0)];

/// Steps of the widening in [`widest`].
const WIDEN: usize = 200;

/// The widest pair on the way from `best` out towards `(from, to)` (both edges moved out by
/// the same amount, up to the nearer end) whose cost is within `tolerance` (relative) of
/// `best`'s, with that cost: where a range of gaps fits alike, the one whose spring carries
/// only the twist beyond the contact. A friction-held load's play trades against Coulomb
/// friction: while the twist sits at the side the motion gives it, edges moved out by `δ`
/// on both sides change the spring's force by `δ · stiffness · side`, which the Coulomb
/// terms take up, and only the crossings of the gap tell them apart; where the crossings
/// are not in the equations (channel 2 has too few transitions while the load stands, so
/// their windows are dropped) the cost is the same to 1e-12 over that whole range.
pub(crate) fn widest(
    best: Best,
    (from, to): (f64, f64),
    tolerance: f64,
    cost: &mut dyn FnMut(f64, f64) -> Option<f64>,
) -> Best {
    let ((lo, hi), c0) = best;
    let room = (lo - from).min(to - hi).max(0.0);
    let mut out = best;
    for k in 1..=WIDEN {
        let delta = room * k as f64 / WIDEN as f64;
        let (l, h) = (lo - delta, hi + delta);
        if let Some(c) = cost(l, h).filter(|c| *c <= c0 * (1.0 + tolerance)) {
            out = ((l, h), c);
        }
    }
    out
}

/// The best [`MINIMA`] local minima of `scan` (the cost at each point of `grid`), each
/// refined by golden section of `at` between its neighbours.
fn refine_edge(grid: &[f64], scan: &[f64], at: &mut dyn FnMut(f64) -> f64) -> Vec<(f64, f64)> {
    let n = grid.len();
    let mut minima: Vec<usize> = (0..n)
        .filter(|&i| scan[i].is_finite())
        .filter(|&i| (i == 0 || scan[i] <= scan[i - 1]) && (i + 1 == n || scan[i] <= scan[i + 1]))
        .collect();
    minima.sort_by(|a, b| scan[*a].total_cmp(&scan[*b]));
    minima
        .into_iter()
        .take(MINIMA)
        .map(|i| golden(grid[i.saturating_sub(1)], grid[(i + 1).min(n - 1)], at))
        .collect()
}

/// The least of `f` over `[a, b]` by golden section (a unimodal bracket assumed), with its value.
fn golden(mut a: f64, mut b: f64, f: &mut dyn FnMut(f64) -> f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..GOLDEN {
        if fc <= fd {
            (b, d, fd) = (d, c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    if fc <= fd {
        (c, fc)
    } else {
        (d, fd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valley far narrower than the grid's step, off every grid point, is found; the
    /// constraint `lower ≤ upper` is kept.
    #[test]
    fn the_search_finds_a_narrow_valley_between_grid_points() {
        let grid: Vec<f64> = (0..GRID).map(|k| -3.0 + 6.0 * k as f64 / (GRID - 1) as f64).collect();
        let narrow =
            |x: f64, at: f64| 1.0 - (-((x - at) / 0.01).powi(2)).exp() + 0.01 * (x - at).abs();
        let mut cost = |lo: f64, hi: f64| Some(narrow(lo, -1.33) + narrow(hi, 1.91));
        let ((lo, hi), c) = search(&grid, None, &mut cost).unwrap();
        assert!((lo + 1.33).abs() < 1e-4 && (hi - 1.91).abs() < 1e-4, "{lo} {hi} {c}");
        let mut crossed = |lo: f64, hi: f64| Some((lo - 1.0).powi(2) + (hi + 1.0).powi(2));
        let ((lo, hi), _) = search(&grid, None, &mut crossed).unwrap();
        assert!(lo <= hi, "{lo} {hi}");
        assert_eq!(search(&[1.0, 1.0], None, &mut cost), None);
        // A flat valley: the widest pair within the tolerance.
        let mut flat =
            |lo: f64, hi: f64| Some(if hi - lo < 3.0 { 1.0 } else { 1.0 + (hi - lo - 3.0) });
        let ((lo, hi), _) = widest(((-0.5, 0.5), 1.0), (-2.0, 2.0), 0.01, &mut flat);
        assert!((hi - lo - 3.0).abs() < 0.03, "{lo} {hi}");
        assert_eq!(search(&grid, None, &mut |_, _| None), None);
    }
}
