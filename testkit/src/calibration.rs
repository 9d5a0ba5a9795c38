//! The exact calibration table of an analog encoder, for tests of the interpolator.

/// `τ − τa` at the `n` equally spaced values `τa = k / n` (lines, `k = 0..n`), where
/// `tau_a(τ)` is the rough position an encoder's signals give at true position `τ`: each
/// point found by bisection (80 steps) on the wrapped difference within `±0.2` lines of
/// `τa`, so `tau_a` must be monotone there and off by less than that. The table the
/// analog interpolator's calibration should find.
///
/// ```
/// // An encoder whose rough position is exact: the table is zero.
/// let table = testkit::calibration_by_bisection(|t| t, 4);
/// assert!(table.iter().all(|e| e.abs() < 1e-12));
/// ```
pub fn calibration_by_bisection(tau_a: impl Fn(f64) -> f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let target = k as f64 / n as f64;
            let diff = |t: f64| {
                let d = tau_a(t) - target;
                d - d.round()
            };
            let (mut lo, mut hi) = (target - 0.2, target + 0.2);
            for _ in 0..80 {
                let m = 0.5 * (lo + hi);
                if diff(m) < 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            0.5 * (lo + hi) - target
        })
        .collect()
}
