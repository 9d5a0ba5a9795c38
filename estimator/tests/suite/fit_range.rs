//! `PolyFit` over the whole range it promises: every order up to `MAX_ORDER` (and none
//! beyond), and windows from microseconds to seconds of stamp clock, each against the
//! polynomial its stamps were placed on.

#![allow(clippy::unwrap_used)]

use estimator::{Direction, PolyFit, Stamp, MAX_ORDER};

const LATE: u64 = 40_000_000_000_000;

/// Stamps at `LATE - dts[k]` whose positions (by their offsets) lie on `p(dt)`, `dt` in
/// ticks before the newest.
fn on(p: &dyn Fn(f64) -> f64, dts: &[u64]) -> Vec<Stamp> {
    dts.iter()
        .enumerate()
        .map(|(k, &dt)| {
            let nominal = 100.5 - k as f64;
            Stamp {
                t: LATE - dt,
                count: 101 - k as i64,
                direction: Direction::Up,
                guessed: false,
                offset: p(dt as f64) - nominal,
            }
        })
        .collect()
}

/// The largest miss of `fit` from `p` over the window and a bit beyond.
fn worst(fit: &PolyFit, p: &dyn Fn(f64) -> f64, span: u64) -> f64 {
    (0..=24u64)
        .map(|k| {
            let dt = span as f64 * (k as f64 / 20.0 - 0.2);
            let t = (LATE as f64 - dt) as u64;
            (fit.eval(t).x - p((LATE as i64 - t as i64) as f64)).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_cubic_over_seconds_is_fitted_as_well_as_over_microseconds() {
    // Sixteen stamps at uneven times over 5 s (10^8 ticks: a shaft turning a few counts a
    // second) and over 50 µs: the same polynomial in the window's own time, recovered to
    // round-off both times.
    for span in [100_000_000u64, 1000] {
        let h = span as f64;
        let p = |dt: f64| {
            let u = -dt / h;
            60.0 + 20.0 * u + 9.0 * u * u - 7.0 * u * u * u
        };
        let dts: Vec<u64> = (0..16u64)
            .map(|k| (span as f64 * (k as f64 / 15.0).powf(1.3)).round() as u64)
            .collect();
        let fit = PolyFit::fit(&on(&p, &dts), 3).unwrap();
        assert_eq!(fit.order(), 3);
        let miss = worst(&fit, &p, span);
        assert!(miss < 1e-9, "span {span}: missed by {miss}");
        // The slope at the newest stamp: 20 counts per window, in counts per tick.
        assert!((fit.eval(LATE).dx - 20.0 / h).abs() < 1e-9 / h, "span {span}");
    }
}

#[test]
fn every_order_up_to_the_highest_fits_and_none_beyond() {
    let dts: Vec<u64> = (0..8u64).map(|k| 700 * k + 13 * k * k).collect();
    let p = |dt: f64| {
        let u = -dt / 5000.0;
        3.0 + u - 2.0 * u * u + 0.5 * u * u * u + 0.25 * u * u * u * u
    };
    let stamps = on(&p, &dts);
    let quartic = PolyFit::fit(&stamps, MAX_ORDER).unwrap();
    assert_eq!(quartic.order(), MAX_ORDER);
    let miss = worst(&quartic, &p, 5000);
    assert!(miss < 1e-9, "quartic missed by {miss}");
    // Exactly enough stamps for the highest order.
    assert!(PolyFit::fit(&stamps[..usize::from(MAX_ORDER) + 1], MAX_ORDER).is_some());
    // Lower orders leave a residual (the quartic's terms they cannot follow).
    let cubic = PolyFit::fit(&stamps, MAX_ORDER - 1).unwrap();
    assert!(cubic.residual() > 1e-6, "cubic residual {}", cubic.residual());
    // Beyond the highest order: no fit, however many stamps.
    assert!(PolyFit::fit(&stamps, MAX_ORDER + 1).is_none());
}
