//! `estimate_corrected` on an encoder whose edges are not where its counts say: the
//! published position, velocity and acceleration are the reference's, in cells of
//! different widths, with the scale and dynamic corrections on top, and the count alone
//! (before any stamp) is the corrected cell's centre.

#![allow(clippy::unwrap_used)]

use estimator::{
    Corrections, Estimate, FitConfig, Flags, Operating, PositionEstimator, Sample,
    TimeStampEstimator, Transition,
};

const HZ: f64 = 20e6;
const T0: u64 = 3_000_000_000;
/// Where each edge of an 8-count encoder really is, counts from its nominal place: cells
/// from 0.83 to 1.15 counts wide.
const EDGES: [f64; 8] = [0.0, 0.08, -0.05, 0.1, -0.07, 0.03, 0.06, -0.04];

fn edge_error(k: i64) -> f64 {
    EDGES[k.rem_euclid(8) as usize]
}

/// A shaft speeding up from 2000 counts/s at 3e5 counts/s²: position (encoder counts, the
/// reference before the scale correction), velocity, at `t` seconds after `T0`.
fn truth(t: f64) -> (f64, f64) {
    let (x0, v, a) = (0.2, 2000.0, 3e5);
    (x0 + v * t + 0.5 * a * t * t, v + a * t)
}
const ACCELERATION: f64 = 3e5;

/// The stored transitions: count `k` entered when the truth passes edge `k`'s real place.
fn transitions() -> Vec<Transition> {
    (1..=40)
        .map(|k: i64| {
            let level = k as f64 - 0.5 + edge_error(k) - 0.2;
            let (v, a) = (2000.0, ACCELERATION);
            let t = (-v + (v * v + 2.0 * a * level).sqrt()) / a;
            Transition { t: T0 + (t * HZ).round() as u64, count: k }
        })
        .collect()
}

/// Runs a fixed quadratic through five stamps, sampling half way between transitions.
fn run(corrections: &Corrections, op: &Operating) -> Vec<(f64, Estimate)> {
    sampled(FitConfig::fixed(2, 5), corrections, op, &[5])
}

/// Runs `config`, sampling each interval between transitions at the given tenths of it.
fn sampled(
    config: FitConfig,
    corrections: &Corrections,
    op: &Operating,
    tenths: &[u64],
) -> Vec<(f64, Estimate)> {
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(config).unwrap();
    let trs = transitions();
    let mut out = Vec::new();
    for pair in trs.windows(2) {
        est.push(pair[0]).unwrap();
        for q in tenths {
            let t = pair[0].t + (pair[1].t - pair[0].t) * q / 10;
            let sample = Sample { t, count: pair[0].count, horizon: 0 };
            let e = est.estimate_corrected(sample, corrections, op);
            if est.history().len() >= 5 {
                out.push(((t - T0) as f64 / HZ, e));
            }
        }
    }
    out
}

fn irregular() -> Corrections {
    let mut c = Corrections::new(8).unwrap();
    c.set_edges(&EDGES).unwrap();
    c
}

#[test]
fn corrected_cells_give_the_true_position_velocity_and_acceleration() {
    let rows = run(&irregular(), &Operating::default());
    assert!(rows.len() > 30);
    for (t, e) in rows {
        let (x, v) = truth(t);
        // Stamps latched to ±25 ns, ~1e-4 counts at these speeds, over ~250 µs intervals:
        // ~1 counts/s of velocity, ~1 % of the acceleration. A cell's width (0.83 to 1.15)
        // applied wrongly is 3 % to 17 % of both, the scale correction 1 %.
        assert!((e.position - x).abs() < 2e-3, "t {t}: x {} vs {x}", e.position);
        assert!((e.velocity - v).abs() < 5.0, "t {t}: v {} vs {v}", e.velocity);
        assert!(
            (e.acceleration - ACCELERATION).abs() < 0.025 * ACCELERATION,
            "t {t}: a {}",
            e.acceleration
        );
        assert_eq!(e.quality.flags, Flags::NONE, "t {t}");
    }
    // Uncorrected, the same stamps give another motion: the corrections matter here.
    let plain = run(&Corrections::new(8).unwrap(), &Operating::default());
    let worst = plain.iter().map(|(t, e)| (e.velocity - truth(*t).1).abs()).fold(0.0, f64::max);
    assert!(worst > 50.0, "uncorrected velocity off by only {worst}");
}

#[test]
fn corrected_cells_give_the_true_position_up_to_their_edges() {
    // The same shaft sampled at every tenth of each interval, the last ones close to the
    // next edge, where rule 4 moves a prediction it doubts: the fits' own scores must be
    // taken in the corrected cells (the newest stamp's correction included), so that an
    // exact motion gives no miss. Measured (16 Dec 2026): 2.7e-4 counts at worst (fixed
    // 2/5 and adaptive); the newest stamp without its correction scores a miss of its
    // edge's error, and gives 0.049 and 0.067.
    for config in [FitConfig::fixed(2, 5), FitConfig::default()] {
        let rows = sampled(config, &irregular(), &Operating::default(), &[1, 3, 5, 7, 8, 9]);
        assert!(rows.len() > 150);
        for (t, e) in rows {
            let (x, _) = truth(t);
            assert!((e.position - x).abs() < 2e-3, "{config:?}, t {t}: x {} vs {x}", e.position);
        }
    }
}

#[test]
fn scale_and_dynamic_corrections_apply_to_the_corrected_cells() {
    // A reference 1 % larger than the encoder says, the torsion of 1.5 V and its rate of
    // 10 V/s, and stamps 20 µs late.
    let mut c = irregular();
    c.set_scale(0.01).unwrap();
    c.set_torsion(0.02, 0.0).unwrap();
    c.set_delay(2e-5).unwrap();
    let op = Operating {
        command: 1.5,
        command_rate: 10.0,
        acceleration: ACCELERATION,
        ..Operating::default()
    };
    for (t, e) in run(&c, &op) {
        let (x, v) = truth(t);
        let want_x = 1.01 * x + 0.02 * 1.5 + v * 2e-5;
        let want_v = 1.01 * v + 0.02 * 10.0 + 2e-5 * ACCELERATION;
        assert!((e.position - want_x).abs() < 2e-3, "t {t}: x {} vs {want_x}", e.position);
        assert!((e.velocity - want_v).abs() < 5.0, "t {t}: v {} vs {want_v}", e.velocity);
    }
}

#[test]
fn without_stamps_the_count_is_its_corrected_cells_centre() {
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(2, 3)).unwrap();
    let mut c = irregular();
    c.set_scale(0.01).unwrap();
    // Count 5's cell runs from edge 5 (4.5 + 0.03) to edge 6 (5.5 + 0.06).
    let e = est.estimate_corrected(Sample::at_freeze(T0, 5), &c, &Operating::default());
    let centre = 0.5 * ((4.5 + 0.03) + (5.5 + 0.06));
    assert!((e.position - 1.01 * centre).abs() < 1e-12, "{}", e.position);
    assert_eq!(e.quality.flags, Flags::NO_STAMPS);
}
