//! The update's fast paths against the general update they stand in for, on random
//! histories: the fixed setting's own update (`fixed.rs`) and the adaptive update's fits
//! kept over cycles without a new stamp must give its estimates to the last bit.

use crate::{
    Corrections, Estimate, FitConfig, Operating, PositionEstimator, Sample, TimeStampEstimator,
    Transition,
};
use proptest::prelude::*;

/// One step of a random history: ticks to the next transition, whether the shaft
/// turns there, how many transitions come before the next estimate (0: another
/// estimate at the same stamps), the freeze's ticks after the newest transition, and
/// whether the estimator is reset first.
type Step = (u64, bool, u8, u64, bool);

fn bits(e: &Estimate) -> [u64; 8] {
    let q = &e.quality;
    [
        e.position.to_bits(),
        e.velocity.to_bits(),
        e.acceleration.to_bits(),
        q.residual.to_bits(),
        u64::from(q.stamps_used),
        u64::from(q.order),
        q.age,
        u64::from(q.flags.bits()),
    ]
}

/// Runs the fast update and the general one side by side on `steps`, plain or with edge
/// corrections (every fifth cycle other ones), and returns the first cycle at which they
/// differ.
fn first_difference<const N: usize>(
    cfg: FitConfig,
    steps: &[Step],
    corrected: bool,
) -> Option<(usize, [u64; 8], [u64; 8])> {
    let mut fast: TimeStampEstimator<N> = TimeStampEstimator::new(cfg).unwrap();
    let mut general = fast;
    general.general = true;
    let mut corrections = Corrections::new(8).unwrap();
    corrections.set_edges(&[0.0, 0.03, -0.02, 0.05, 0.0, -0.04, 0.01, 0.02]).unwrap();
    // Now and then other corrections at the same stamps: the offsets change, not the stamps.
    let mut other = corrections.clone();
    other.set_edges(&[0.0, -0.01, 0.04, 0.0, 0.02, -0.03, 0.0, 0.01]).unwrap();
    let op = Operating::default();
    let (mut t, mut count, mut up) = (7_000_000_000_000u64, 1000i64, true);
    for (cycle, &(dt, turn, pushes, after, reset)) in steps.iter().enumerate() {
        if reset {
            fast.reset();
            general.reset();
        }
        for _ in 0..pushes {
            up ^= turn;
            t += dt;
            count += if up { 1 } else { -1 };
            let tr = Transition { t, count };
            fast.push(tr).unwrap();
            general.push(tr).unwrap();
        }
        let sample = Sample { t: t + after, count, horizon: (cycle as u64 % 3) * 400 };
        let which = if cycle % 5 == 4 { &other } else { &corrections };
        let (a, b) = if corrected {
            (
                fast.estimate_corrected(sample, which, &op),
                general.estimate_corrected(sample, which, &op),
            )
        } else {
            (fast.estimate(sample), general.estimate(sample))
        };
        let (a, b) = (bits(&a), bits(&b));
        let noise = (fast.edge_noise().to_bits(), general.edge_noise().to_bits());
        if a != b || noise.0 != noise.1 {
            return Some((cycle, a, b));
        }
    }
    None
}

fn step() -> impl Strategy<Value = Step> {
    (
        prop_oneof![50u64..400, 400u64..5000, 5000u64..60_000],
        prop::bool::weighted(0.08),
        prop_oneof![8 => Just(1u8), 1 => Just(0u8), 1 => 2u8..4],
        0u64..6000,
        prop::bool::weighted(0.01),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The fixed update gives the general update's estimate to the last bit, on random
    /// histories (irregular intervals, reversals, several transitions or none between
    /// estimates, resets), plain and corrected, on a history just the window deep and
    /// on a deeper one.
    #[test]
    fn the_fixed_path_is_the_general_update_bit_for_bit(
        order in 1u8..=4,
        extra in 0u8..12,
        steps in prop::collection::vec(step(), 40..160),
        corrected in any::<bool>(),
    ) {
        let stamps = (order + 1 + extra).min(16);
        let cfg = FitConfig::fixed(order, stamps);
        let short = match stamps {
            2 => first_difference::<2>(cfg, &steps, corrected),
            3 => first_difference::<3>(cfg, &steps, corrected),
            5 => first_difference::<5>(cfg, &steps, corrected),
            _ => None,
        };
        prop_assert_eq!(short, None, "history {} deep", stamps);
        let deep = first_difference::<16>(cfg, &steps, corrected);
        prop_assert_eq!(deep, None, "history 16 deep");
    }

    /// The adaptive update that keeps its fits over cycles without a new stamp gives the
    /// estimate of the one that chooses them afresh every cycle, to the last bit, on the
    /// same random histories: the default (32 stamps) and a 16- and 5-stamp maximum.
    #[test]
    fn kept_fits_are_the_fits_chosen_afresh_bit_for_bit(
        window in prop_oneof![Just(5u8), Just(16u8), Just(32u8)],
        steps in prop::collection::vec(step(), 40..160),
        corrected in any::<bool>(),
    ) {
        let cfg = FitConfig { stamps: window, ..FitConfig::default() };
        prop_assert_eq!(first_difference::<32>(cfg, &steps, corrected), None);
    }
}
