//! Through the whole pipeline (world → device → recording): every stored stamp lies within
//! one clock tick of the analytic crossing time, and no transition is missing or extra.

use crate::record_support;

use std::f64::consts::TAU;

use record_support::{record, CLOCK_HZ};

/// Expected (time, count) of x = A sin(ωt) rad read with `cpr` counts per revolution.
fn expected(a_rad: f64, f: f64, cpr: f64, t_end: f64) -> Vec<(f64, i64)> {
    let a = a_rad * cpr / TAU;
    let omega = TAU * f;
    let mut out = Vec::new();
    let top = a.floor() as i64 + 1;
    for c in -top..=top {
        let level = c as f64 - 0.5;
        if level.abs() >= a {
            continue;
        }
        let s = (level / a).asin();
        for n in -1..=(t_end * f).ceil() as i64 {
            for (ph, count) in [(s, c), (std::f64::consts::PI - s, c - 1)] {
                let t = (ph + TAU * n as f64) / omega;
                if t > 0.0 && t < t_end {
                    out.push((t, count));
                }
            }
        }
    }
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out
}

#[test]
fn every_stored_stamp_is_within_a_tick_of_the_analytic_crossing() {
    let r = record("sine-400-hz", &[]);
    // The last freeze is at 0.0099 s; transitions after it are not stored yet.
    let t_last = 99.0 / 10_000.0;
    for (ch, cpr) in [(1_u8, 400.0), (2, 20_000.0)] {
        let want = expected(0.16, 400.0, cpr, t_last);
        let got: Vec<_> = r.rec.edges_of(ch).collect();
        assert_eq!(got.len(), want.len(), "channel {ch}: number of stored transitions");
        // 4 periods of a swing over ±4.07 (ch1) / ±509 (ch2) counts.
        assert!(want.len() > if ch == 1 { 60 } else { 8000 });
        for (e, (t, c)) in got.iter().zip(&want) {
            assert_eq!(e.count, *c, "channel {ch} at {t} s");
            let tick = t * CLOCK_HZ;
            assert!(
                (e.t as f64 - tick).abs() <= 1.0,
                "channel {ch}, count {c}: stamp {} vs analytic {tick}",
                e.t
            );
        }
    }
}

#[test]
fn truth_at_cycles_and_edges_is_the_analytic_position() {
    let r = record("sine-400-hz", &[]);
    for c in &r.truth.cycles {
        let t = c.cycle as f64 / 10_000.0;
        let x = 0.16 * (TAU * 400.0 * t).sin();
        assert!((c.x_true - x * 400.0 / TAU).abs() < 1e-9, "cycle {}", c.cycle);
        assert!((c.x2_true.unwrap() - x * 20_000.0 / TAU).abs() < 1e-7);
    }
    // Without effects a transition lies exactly on its threshold, count ∓ 0.5.
    assert_eq!(r.truth.edges.len(), r.rec.edges.len());
    for (e, t) in r.rec.edges.iter().zip(&r.truth.edges) {
        assert_eq!((e.t, e.ch, e.count), (t.t, t.ch, t.count));
        assert_eq!((t.x_true - t.count as f64).abs(), 0.5);
    }
    // Freeze counts are the counts of the truth at the freeze.
    for (c, t) in r.rec.cycles.iter().zip(&r.truth.cycles) {
        assert_eq!(c.ch1, (t.x_true + 0.5).floor() as i64);
    }
}
