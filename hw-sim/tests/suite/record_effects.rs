//! Each encoder effect leaves its signature in a recording: channel 1 minus the channel-2
//! reference (scaled to channel-1 counts), at channel 1's stamps.

use crate::record_support;

use std::f64::consts::TAU;

use record_support::{ch1_minus_ch2, mean, record, sine_fit, CLOCK_HZ};

fn once_per_rev_amplitude(sets: &[&str]) -> (f64, f64) {
    let r = record("cruise-20-rad-s", sets);
    let samples: Vec<(f64, f64)> =
        ch1_minus_ch2(&r.rec).iter().map(|c| (TAU * c.x1 / 400.0, c.diff)).collect();
    assert!(samples.len() > 1000);
    let (amp, phase, _) = sine_fit(&samples);
    (amp, phase)
}

#[test]
fn eccentricity_shows_as_a_once_per_revolution_error_of_its_amplitude() {
    let (amp, phase) = once_per_rev_amplitude(&[
        "encoders.ch1.eccentricity.amplitude=0.1",
        "encoders.ch1.eccentricity.phase=0.5",
    ]);
    assert!((amp - 0.1).abs() <= 0.01, "amplitude {amp}");
    assert!((phase - 0.5).abs() < 0.1, "phase {phase}");
    let (ideal, _) = once_per_rev_amplitude(&[]);
    assert!(ideal < 0.005, "ideal encoder shows {ideal}");
}

/// The mean difference at the transitions whose count mod 4 is `k`, for each `k`.
fn by_count_mod_4(c: Vec<record_support::Compared>) -> impl Fn(i64) -> f64 {
    move |k| mean(c.iter().filter(|x| x.count.rem_euclid(4) == k).map(|x| x.diff))
}

#[test]
fn quadrature_phase_error_shows_as_a_count_mod_4_pattern() {
    // 18 electrical degrees: track B's transitions (count mod 4 = 2 and 0) lie 0.2 counts
    // late, so the reading there is 0.2 counts low.
    let r = record("cruise-20-rad-s", &["encoders.ch1.quadrature.phase_error_deg=18.0"]);
    let by = by_count_mod_4(ch1_minus_ch2(&r.rec));
    let (a_rise, b_rise, a_fall, b_fall) = (by(1), by(2), by(3), by(0));
    assert!((b_rise - a_rise + 0.2).abs() < 0.01, "{b_rise} vs {a_rise}");
    assert!((b_fall - a_fall + 0.2).abs() < 0.01, "{b_fall} vs {a_fall}");
    assert!((a_rise - a_fall).abs() < 0.01);
}

#[test]
fn duty_cycle_error_moves_rise_and_fall_apart() {
    // Track A high 55 % of a line: it rises 0.1 counts early and falls 0.1 counts late.
    let r = record("cruise-20-rad-s", &["encoders.ch1.quadrature.duty_a=0.55"]);
    let by = by_count_mod_4(ch1_minus_ch2(&r.rec));
    assert!((by(1) - by(3) - 0.2).abs() < 0.01, "{} {}", by(1), by(3));
    assert!((by(2) - by(0)).abs() < 0.01);
}

#[test]
fn line_errors_from_a_table_show_on_their_line() {
    let mut table = vec!["0.0"; 100];
    table[10] = "0.15";
    let set = format!("encoders.ch1.line_errors.table=[{}]", table.join(","));
    let r = record("cruise-20-rad-s", &[&set]);
    let c = ch1_minus_ch2(&r.rec);
    let line = |x: &&record_support::Compared| (x.count - 1).rem_euclid(400) / 4;
    let on: Vec<f64> = c.iter().filter(|x| line(x) == 10).map(|x| x.diff).collect();
    let off: Vec<f64> = c.iter().filter(|x| line(x) != 10).map(|x| x.diff).collect();
    assert!(on.len() >= 8);
    assert!((mean(on) + 0.15).abs() < 0.01);
    assert!(mean(off).abs() < 0.01);
}

#[test]
fn random_line_errors_have_their_sigma() {
    // 100 independent line displacements of sigma 0.05 counts, each seen ~3 times a run.
    let r = record("cruise-20-rad-s", &["encoders.ch1.line_errors.sigma=0.05"]);
    let c = ch1_minus_ch2(&r.rec);
    let m = mean(c.iter().map(|x| x.diff));
    let var = mean(c.iter().map(|x| (x.diff - m).powi(2)));
    let sd = var.sqrt();
    assert!((sd - 0.05).abs() < 0.01, "sd {sd}");
}

#[test]
fn jitter_shows_as_noise_of_its_sigma_on_the_stamps() {
    let r = record("cruise-20-rad-s", &["encoders.ch1.jitter.sigma=1e-6"]);
    let k = 400.0 / TAU;
    let residuals: Vec<f64> = r
        .rec
        .edge_positions(1)
        .iter()
        .filter_map(|p| p.position.map(|x| p.t as f64 / CLOCK_HZ - x / (20.0 * k)))
        .collect();
    let m = mean(residuals.iter().copied());
    let sd = mean(residuals.iter().map(|r| (r - m).powi(2))).sqrt();
    assert!((sd - 1e-6).abs() < 0.1e-6, "sd {sd}");
    // And the truth knows where the shaft really was at each jittered stamp.
    for (e, t) in r.rec.edges.iter().zip(&r.truth.edges).filter(|(e, _)| e.ch == 1) {
        let x = 20.0 * k * (e.t as f64 / CLOCK_HZ);
        assert!((t.x_true - x).abs() < 2e-3, "{} vs {x}", t.x_true);
    }
}
