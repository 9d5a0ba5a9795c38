//! Where channel 2's reference is not a measurement: a channel-1 transition inside a long
//! silence of channel 2, across which the reference is only the straight line between the
//! transitions before and after it.
//!
//! Where channel 2 is silent for [`SILENCE_S`] or more, and at least [`SLOWER`] times longer
//! than the interval before or after it, the reference body stood or turned inside the
//! silence (a friction-held load while the motor crosses its play, a shaft turning within
//! one reference count): its motion there is not the line, and all the recording says is
//! that it stayed within the count it was in. The residual at such a transition is known
//! only up to that count: the part of it that some position inside the count explains is
//! the reference's own ignorance, set aside (no weight in the residual's rms, floor,
//! verdict and where it lives, nor in whether the driven load is proposed); what lies
//! beyond the count is a measurement and is kept. The driven load's fit still weighs the
//! whole residual there: censored within the count, its load was free to sit anywhere in
//! it while the motor crosses the gap, and the fit used that freedom (hysteresis, motion 1:
//! replay velocity error 20.0 -> 78.0 and 9.1 -> 107.7 counts/s on seeds 7 and 8); the
//! standstills' residual, a count wide, is what holds the crossing in place. On hysteresis seed 7, motion 1, these are 0.8 % of the
//! transitions and held 91.6 % of the true load's squared residual
//! (`hidden_effects::where_the_true_play_loads_leave_their_residual`). A slow, steady motion
//! whose intervals are all long is not a silence (its intervals are alike: the line is its
//! motion), and neither is a gap of lost transitions (more than one count across it).

use crate::data::Edges;

/// Shortest silence of channel 2 whose interpolation is not trusted, s (the identification's
/// standstills use the same, [`crate::shaft_identification`]).
pub const SILENCE_S: f64 = 2e-3;
/// A silence is the body standing or turning only when the interval before or after it is
/// this many times shorter (a steady motion's intervals are alike).
pub const SLOWER: f64 = 3.0;
/// Most reference counts across a silence (a little over one, for rounding); more is lost
/// transitions, not a standstill (the identification's standstills use the same).
pub(crate) const COUNTS: f64 = 1.01;

/// Channel 2's transitions `(tick, position in channel-1 counts)` in time order, and a cursor
/// for queries in time order.
pub(crate) struct Silences<'a> {
    points: &'a [(u64, f64)],
    i: usize,
    /// The silence's least length, ticks.
    min_ticks: f64,
    /// One reference count, channel-1 counts (its magnitude).
    step: f64,
}

impl<'a> Silences<'a> {
    /// Over `points`, on a device clock of `clock_hz`, one reference count `step` channel-1
    /// counts.
    pub(crate) fn new(points: &'a [(u64, f64)], clock_hz: f64, step: f64) -> Self {
        Silences { points, i: 0, min_ticks: SILENCE_S * clock_hz, step: step.abs() }
    }

    /// Where the reference at tick `t` is interpolated across a silence, the range of what
    /// the reference's true value may be less the interpolated one, `[lower, upper]`
    /// (channel-1 counts, `lower <= 0 <= upper`): within the count between the two
    /// transitions, or within a count either side of one edge crossed back. `None` where the
    /// interpolation is trusted. Calls must come in time order.
    pub(crate) fn slack(&mut self, t: u64) -> Option<[f64; 2]> {
        let p = self.points;
        while self.i + 1 < p.len() && p[self.i + 1].0 < t {
            self.i += 1;
        }
        let (a, b) = (*p.get(self.i)?, *p.get(self.i + 1)?);
        if t < a.0 || t > b.0 {
            return None;
        }
        let span = (b.0 - a.0) as f64;
        let moved = (b.1 - a.1).abs();
        if span < self.min_ticks || moved > COUNTS * self.step {
            return None;
        }
        let before = self.i.checked_sub(1).and_then(|k| p.get(k)).map(|q| (a.0 - q.0) as f64);
        let after = p.get(self.i + 2).map(|q| (q.0 - b.0) as f64);
        let shorter = before.into_iter().chain(after).fold(f64::INFINITY, f64::min);
        if span < SLOWER * shorter {
            return None;
        }
        let x = a.1 + (t - a.0) as f64 / span * (b.1 - a.1);
        // Moved one count: the body was between the two edges. The same edge crossed back:
        // it was within a count on one side, which side the positions do not say.
        let (lo, hi) = if moved > 0.5 * self.step {
            (a.1.min(b.1), a.1.max(b.1))
        } else {
            (a.1 - self.step, a.1 + self.step)
        };
        Some([(lo - x).min(0.0), (hi - x).max(0.0)])
    }
}

/// The part of the residual `r` at transition `i` of `d` that no reference inside the
/// unresolved count explains (`r` itself where the reference is resolved); `None` where the
/// whole of it lies within that count.
pub(crate) fn beyond(d: &Edges, i: usize, r: f64) -> Option<f64> {
    match d.slack(i) {
        None => Some(r),
        Some([lo, hi]) => {
            let e = r - r.clamp(lo, hi);
            (e != 0.0).then_some(e)
        }
    }
}

/// The residual `r` over the transitions of `d` as its statistics see it ([`beyond`]), with
/// those transitions, and how many were set aside; `None` when the reference is resolved
/// at every transition (then `d` and `r` are what they see).
pub(crate) fn heard(d: &Edges, r: &[f64]) -> Option<(Edges, Vec<f64>, usize)> {
    let n = r.len().min(d.len());
    if !(0..n).any(|i| d.slack(i).is_some()) {
        return None;
    }
    // The offset is arbitrary (refitted with every model): the one of the transitions
    // whose reference is resolved.
    let mut r = r[..n].to_vec();
    less_mean(d, &mut r);
    let values: Vec<Option<f64>> = (0..n).map(|i| beyond(d, i, r[i])).collect();
    let keep: Vec<bool> = values.iter().map(Option::is_some).collect();
    let set_aside = keep.iter().filter(|k| !**k).count();
    Some((d.select(&keep), values.into_iter().flatten().collect(), set_aside))
}

/// The rms of the residual `r` as its statistics see it ([`heard`]).
pub(crate) fn rms(d: &Edges, r: &[f64]) -> f64 {
    match heard(d, r) {
        Some((_, v, _)) => crate::noise::rms(&v),
        None => crate::noise::rms(r),
    }
}

/// `r` less its mean over the transitions whose reference is resolved (an unresolved one's
/// residual is not a measurement of the offset either).
pub(crate) fn less_mean(d: &Edges, r: &mut [f64]) {
    let (sum, count) = r
        .iter()
        .enumerate()
        .filter(|(i, _)| d.slack(*i).is_none())
        .fold((0.0, 0usize), |(s, k), (_, v)| (s + v, k + 1));
    let mean = sum / count.max(1) as f64;
    r.iter_mut().for_each(|v| *v -= mean);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 MHz clock; channel 2 every 10 µs one count (0.02 channel-1 counts) apart, then
    /// silent for 5 ms, then moving again.
    fn points(silent_counts: f64) -> Vec<(u64, f64)> {
        let mut p: Vec<(u64, f64)> = (0..100).map(|k| (10 * k, 0.02 * k as f64)).collect();
        let (t, x) = p[99];
        p.extend((0..100).map(|k| (t + 5000 + 10 * k, x + 0.02 * silent_counts + 0.02 * k as f64)));
        p
    }

    #[test]
    fn a_standstill_within_one_count_is_unresolved_and_a_steady_motion_is_not() {
        let p = points(1.0);
        let mut s = Silences::new(&p, 1e6, 0.02);
        assert_eq!(s.slack(500), None, "moving");
        let [lo, hi] = s.slack(990 + 2500).expect("inside the silence");
        // Half-way along the line across the count: half a count either side.
        assert!((lo + 0.01).abs() < 1e-12 && (hi - 0.01).abs() < 1e-12, "{lo} {hi}");
        assert_eq!(s.slack(990 + 5000 + 500), None, "moving again");
        // Lost transitions (ten counts across the silence) are no standstill.
        let p = points(10.0);
        assert_eq!(Silences::new(&p, 1e6, 0.02).slack(990 + 2500), None);
        // A slow steady motion: every interval 4 ms, the line is its motion.
        let p: Vec<(u64, f64)> = (0..50).map(|k| (4000 * k, 0.02 * k as f64)).collect();
        let mut s = Silences::new(&p, 1e6, 0.02);
        assert!((1..190).all(|k| s.slack(1000 * k).is_none()));
    }
}
