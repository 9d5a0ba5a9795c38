//! The bias of a candidate's extrapolation, learned from its one-interval misses as the
//! next term of its Taylor series and carried to any distance from the newest stamp.
//!
//! A least-squares polynomial of order `p` that misses the motion's next term misses a
//! stamp `I` ticks ahead by about `β I^q`, `q = p + 1`, plus noise: `m = β I^q + ε`, with
//! `Var ε = σ² (1 + h)` for edge noise `σ` and the fit's leverage `h`. The misses of
//! successive stamps, whose intervals `I_k` differ (they lengthen toward a turn), give
//! `β` by weighted least squares, exponentially forgotten: `β̂ = Σ w m I^q / Σ w I^(2q)`.
//! At a freeze `a` ticks past the newest stamp the bias is `β̂ a^q`: at a turn, where
//! the shaft is slowest and the freeze furthest from any stamp, it grows as the
//! truncation term does, which a miss scaled only to one newest interval cannot follow.
//!
//! `β̂` holds noise: with the forgetting's weights `w_k = g (1 − g)^k`,
//! `Var β̂ ≈ σ² (1 + h) · g / (2 − g) / Σ w I^(2q)` (exact for equal intervals), so the
//! square bias at the freeze, less that variance carried the same way, is an unbiased
//! estimate of the square of the truncation error there ([`TaylorBias::square_at`]).

/// Ticks per unit of the intervals in the sums (keeps `I^(2q)`, up to `q = 4`, well inside
/// `f64` for any interval a 50-bit stamp clock gives).
const UNIT_TICKS: f64 = 1e4;

/// The running sums of one candidate's misses against its newest intervals.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct TaylorBias {
    /// `Σ w m I^q`.
    moment: f64,
    /// `Σ w I^(2q)` (0 before the first miss).
    weight: f64,
}

impl TaylorBias {
    /// [`add_at_power`](Self::add_at_power) of a stamp `interval` ticks after the one
    /// before, for a fit of order `order` (the tests' form).
    #[cfg(test)]
    pub fn add(&mut self, miss: f64, interval: f64, order: u8, gain: f64) {
        self.add_at_power(miss, Self::interval_power(interval, order), gain);
    }

    /// `I^q` for an `interval` in ticks and a fit of order `order` (`q = order + 1`, `I` in
    /// the sums' unit): the same for every candidate of that order, so a caller scoring many
    /// computes it once.
    #[inline]
    pub fn interval_power(interval: f64, order: u8) -> f64 {
        (interval / UNIT_TICKS).powi(i32::from(order) + 1)
    }

    /// [`add_at_usable_power`](Self::add_at_usable_power), skipping a power that is not
    /// [`usable`](Self::usable).
    #[cfg(test)]
    pub fn add_at_power(&mut self, miss: f64, iq: f64, gain: f64) {
        if Self::usable(iq) {
            self.add_at_usable_power(miss, iq, gain);
        }
    }

    /// Whether a stamp whose interval has the power `iq` can add a miss (a positive,
    /// finite power).
    #[inline]
    pub fn usable(iq: f64) -> bool {
        iq.is_finite() && iq > 0.0
    }

    /// Adds a miss `miss` (counts) of a stamp whose interval after the one before has the
    /// power `iq` ([`interval_power`](Self::interval_power)), known to be
    /// [`usable`](Self::usable) (a caller adding many misses at one power checks it once),
    /// with the newest miss weighing `gain`.
    #[inline]
    pub fn add_at_usable_power(&mut self, miss: f64, iq: f64, gain: f64) {
        if !miss.is_finite() {
            return;
        }
        if self.weight == 0.0 {
            (self.moment, self.weight) = (miss * iq, iq * iq);
        } else {
            self.moment += gain * (miss * iq - self.moment);
            self.weight += gain * (iq * iq - self.weight);
        }
    }

    /// The estimated bias `β̂ a^q` of a fit of order `order`, `age` ticks past the newest
    /// stamp, counts; `None` before the first miss.
    pub fn at(&self, age: f64, order: u8) -> Option<f64> {
        (self.weight > 0.0).then(|| self.moment / self.weight * Self::power(age, order))
    }

    /// The square bias at `age` less its noise: `(β̂ a^q)² − noise² (1 + h) · g / (2 − g)
    /// · a^(2q) / Σ w I^(2q)` for a miss variance `noise² (1 + h)` and the sums' `gain`,
    /// at least 0; 0 before the first miss.
    pub fn square_at(&self, age: f64, order: u8, miss_variance: f64, gain: f64) -> f64 {
        let Some(bias) = self.at(age, order) else {
            return 0.0;
        };
        let aq = Self::power(age, order);
        let noise = miss_variance * gain / (2.0 - gain) * aq * aq / self.weight;
        let square = bias * bias - noise;
        if square.is_finite() {
            square.max(0.0)
        } else {
            0.0
        }
    }

    /// `(ticks / UNIT_TICKS)^(order + 1)`.
    fn power(ticks: f64, order: u8) -> f64 {
        (ticks.max(0.0) / UNIT_TICKS).powi(i32::from(order) + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bias_follows_the_next_power_of_the_interval_and_the_age() {
        // A line (q = 2) missing by 3e-10 · I² counts: intervals of 2e4 then lengthening
        // to 5e4 ticks (a shaft slowing toward a turn) give β exactly, and at a freeze
        // 8e4 ticks past the newest stamp the bias is 3e-10 · 6.4e9 = 1.92 counts.
        let mut b = TaylorBias::default();
        assert_eq!(b.at(1e4, 1), None);
        for k in 0..40 {
            let interval = 2e4 + 750.0 * k as f64;
            b.add(3e-10 * interval * interval, interval, 1, 0.1);
        }
        let at = b.at(8e4, 1).unwrap();
        assert!((at - 1.92).abs() < 1e-9, "{at}");
        // A quadratic's (q = 3) bias grows with the cube of the age.
        let mut c = TaylorBias::default();
        for _ in 0..5 {
            c.add(0.01, 1e4, 2, 0.1);
        }
        assert!((c.at(2e4, 2).unwrap() - 0.08).abs() < 1e-12);
        assert!(c.at(0.0, 2).unwrap().abs() < 1e-15);
    }

    #[test]
    fn the_square_bias_discounts_the_noise_of_its_estimate() {
        // Equal intervals of 1e4 ticks, a mean miss of 0.02: at one interval the square
        // bias 4e-4 less the noise of the mean, 1e-3 · 0.1 / 1.9.
        let mut b = TaylorBias::default();
        for _ in 0..100 {
            b.add(0.02, 1e4, 2, 0.1);
        }
        let want = 4e-4 - 1e-3 * 0.1 / 1.9;
        assert!((b.square_at(1e4, 2, 1e-3, 0.1) - want).abs() < 1e-15);
        // Both carried to twice the age: times 2^6.
        assert!((b.square_at(2e4, 2, 1e-3, 0.1) - 64.0 * want).abs() < 1e-12);
        // All noise: nothing.
        assert_eq!(b.square_at(1e4, 2, 1.0, 0.1), 0.0);
        // Unusable input is skipped.
        b.add(f64::NAN, 1e4, 2, 0.1);
        b.add(0.5, 0.0, 2, 0.1);
        assert!((b.square_at(1e4, 2, 1e-3, 0.1) - want).abs() < 1e-15);
        assert_eq!(TaylorBias::default().square_at(1e4, 2, 1e-3, 0.1), 0.0);
    }
}
