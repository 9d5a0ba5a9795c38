//! Seeded standard normal numbers (Box–Muller), so the world needs no distribution crate.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// One standard normal sample from `rng`.
pub(crate) fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    // u1 in (0, 1] keeps the logarithm finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
