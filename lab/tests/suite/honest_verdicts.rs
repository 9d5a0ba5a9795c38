//! Honest verdicts: a noise floor never above the residual, implausible parameters marked,
//! and an effect the library does not have reported as such, with where the residual lives.

use crate::common;

use lab::{Effect, Model};

#[test]
fn a_vibration_the_library_lacks_gets_no_confident_candidate_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = common::record(
        &common::scenario(common::PROFILE, "", ""),
        tmp.path(),
        "plain",
    );
    // The encoder's mount vibrates at 37 Hz, 0.05 counts: a reading error periodic in time,
    // not in angle, velocity or anything the library's effects follow.
    let rec = common::shifted(&plain, tmp.path(), "vibration", |t, v| {
        if v > 0.0 {
            -0.05 * (std::f64::consts::TAU * 37.0 * t).sin() / v
        } else {
            0.0
        }
    });
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    assert_eq!(d.outcome, "unexplained", "{}", d.text());
    assert!(
        d.verdict
            .starts_with("no effect in the library explains it"),
        "{}",
        d.verdict
    );
    assert!(d.rms_left > 2.0 * d.noise_floor, "{}", d.text());
    let first = &d.left_structure[0];
    assert_eq!(first.axis, "time (periodic)", "{:?}", d.left_structure);
    assert!(first.detail.starts_with("37."), "{}", first.detail);
    assert!(d.verdict.contains("time (periodic)"), "{}", d.verdict);
}

#[test]
fn the_noise_floor_never_exceeds_the_residual() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.quadrature]\nphase_error_deg = 12.0\nduty_a = 0.48\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "quad",
    );
    let (_, data) = lab::open(&rec).unwrap();
    let ideal = Model::default();
    let c = lab::compare(&data, &ideal);
    assert!(
        c.noise_floor <= c.rms,
        "floor {} rms {}",
        c.noise_floor,
        c.rms
    );
    // Neighbouring residuals alternate with the quadrature pattern: differences of
    // neighbours alone would put the floor above the residual. Same-class differences see
    // only the noise.
    assert!(
        c.noise_floor < 0.2 * c.rms,
        "floor {} rms {}",
        c.noise_floor,
        c.rms
    );
    let d = lab::diagnose(&data, &ideal);
    assert!(d.noise_floor <= d.rms_left, "{}", d.text());
    assert_eq!(d.outcome, "explained", "{}", d.text());
    assert_eq!(d.candidates[0].effect, Effect::QuadraturePhase);
    assert!(d.noise_floor_method.contains("count mod 4"));
}

#[test]
fn a_lead_is_marked_implausible_and_says_what_it_would_mean() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = common::record(
        &common::scenario(common::PROFILE, "", ""),
        tmp.path(),
        "plain",
    );
    // Stamps 20 µs early: no signal path does that.
    let rec = common::shifted(&plain, tmp.path(), "early", |_, _| -20e-6);
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    // The same column read physically: a twist growing with velocity, encoder leading.
    let first = &d.candidates[0];
    assert_eq!(first.effect, Effect::ViscousTorsion, "{}", d.text());
    let k = first.params["counts_per_velocity"].as_f64().unwrap();
    assert!((k - 20e-6).abs() < 2e-6, "counts_per_velocity {k}");
    assert!(first.implausible.is_none());
    // The delay explains as much, but as a lead: marked, with what it would mean.
    let delay = d
        .insignificant
        .iter()
        .chain(&d.candidates)
        .find(|c| c.effect == Effect::Delay)
        .unwrap();
    let seconds = delay.params["seconds"].as_f64().unwrap();
    assert!((seconds + 20e-6).abs() < 2e-6, "delay {seconds}");
    let why = delay.implausible.as_deref().unwrap_or_default();
    assert!(why.contains("is a lead"), "{why}");
    assert!(why.contains("viscous load"), "{why}");
}
