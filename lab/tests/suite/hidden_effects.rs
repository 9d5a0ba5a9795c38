//! For each effect, a recording that contains it (with edge jitter and the reference's own
//! quantization): diagnose on the ideal model names it first, add + compare lowers the
//! residual at least 5× (or to the noise floor), and replay with the new model lowers the
//! estimator's own error.

use crate::common;

use std::path::Path;

use lab::{Effect, Model, ReplayConfig};

/// The dynamics of the hw-sim torsion scenario: a soft shaft driven by a 2 Hz sine command.
const TORSION: &str = r#"
[command]
kind = "sine"
amplitude = 0.1
frequency = 2.0
phase = 1.5707963267948966

[plant]
kind = "dynamics"
step = 10e-6

[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
viscous = 1e-5

[plant.load]
inertia = 4e-5
viscous = 2e-5

[plant.shaft]
stiffness = 0.1
damping = 9e-4
"#;

/// Play in a stiff coupling, driven by a sine command.
const BACKLASH: &str = r#"
[command]
kind = "sine"
amplitude = 0.05
frequency = 2.0

[plant]
kind = "dynamics"

[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5

[plant.load]
inertia = 1e-5
viscous = 1e-6

[plant.shaft]
stiffness = 10.0
damping = 7e-3
backlash = 0.05
"#;

struct Outcome {
    first: Option<Effect>,
    rms_before: f64,
    rms_after: f64,
    noise_floor: f64,
    replay_before: lab::ReplaySummary,
    replay_after: lab::ReplaySummary,
    model: Model,
}

/// diagnose → add the first candidate → compare and replay before and after.
fn run(rec_dir: &Path, effect: Effect) -> Outcome {
    let (rec, data) = lab::open(rec_dir).unwrap();
    let ideal = Model::default();
    let d = lab::diagnose(&data, &ideal);
    let model = lab::add(&data, &ideal, effect).unwrap();
    let before = lab::compare(&data, &ideal);
    let after = lab::compare(&data, &model);
    let cfg = ReplayConfig::default();
    let (_, replay_before) = lab::replay(&rec, Some(&data), &ideal, &cfg, &mut |_, _| {}).unwrap();
    let (_, replay_after) = lab::replay(&rec, Some(&data), &model, &cfg, &mut |_, _| {}).unwrap();
    let (rms_before, rms_after) = if effect == Effect::ClockDrift {
        (before.freeze.rms_ticks, after.freeze.rms_ticks)
    } else {
        (before.rms, after.rms)
    };
    Outcome {
        first: d.candidates.first().map(|c| c.effect),
        rms_before,
        rms_after,
        noise_floor: if effect == Effect::ClockDrift {
            0.5
        } else {
            after.noise_floor
        },
        replay_before,
        replay_after,
        model,
    }
}

fn assert_found(o: &Outcome, effect: Effect) {
    assert_eq!(o.first, Some(effect), "diagnose must name {effect} first");
    assert!(
        o.rms_after * 5.0 <= o.rms_before || o.rms_after <= 1.5 * o.noise_floor,
        "{effect}: residual {} -> {} (noise floor {})",
        o.rms_before,
        o.rms_after,
        o.noise_floor
    );
    assert!(o.model.has(effect));
}

fn assert_position_error_falls(o: &Outcome, factor: f64) {
    let (b, a) = (
        o.replay_before.rms_position.unwrap(),
        o.replay_after.rms_position.unwrap(),
    );
    assert!(
        a * factor <= b,
        "replay rms position {b} -> {a}, expected a fall of {factor}x"
    );
}

#[test]
fn eccentricity_is_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.15\nphase = 0.7\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "ecc",
    );
    let o = run(&rec, Effect::Eccentricity);
    assert_found(&o, Effect::Eccentricity);
    let e = o.model.eccentricity.unwrap();
    assert!(
        (e.amplitude - 0.15).abs() < 0.01,
        "amplitude {}",
        e.amplitude
    );
    assert_position_error_falls(&o, 3.0);
}

#[test]
fn quadrature_phase_is_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.quadrature]\nphase_error_deg = 12.0\nduty_a = 0.48\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "quad",
    );
    let o = run(&rec, Effect::QuadraturePhase);
    assert_found(&o, Effect::QuadraturePhase);
    assert_position_error_falls(&o, 3.0);
    let v = (
        o.replay_before.rms_velocity.unwrap(),
        o.replay_after.rms_velocity.unwrap(),
    );
    assert!(v.1 * 3.0 < v.0, "velocity error {v:?}");
}

#[test]
fn line_errors_are_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.line_errors]\nsigma = 0.04\nseed = 3\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "lines",
    );
    let o = run(&rec, Effect::LineErrors);
    assert_found(&o, Effect::LineErrors);
    assert_position_error_falls(&o, 3.0);
}

#[test]
fn delay_is_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = common::record(
        &common::scenario(common::PROFILE, "", ""),
        tmp.path(),
        "plain",
    );
    let rec = common::delayed(&plain, tmp.path(), "late", 20e-6);
    let o = run(&rec, Effect::Delay);
    assert_found(&o, Effect::Delay);
    let d = o.model.delay.unwrap().seconds;
    assert!((d - 20e-6).abs() < 2e-6, "delay {d}");
    assert_position_error_falls(&o, 2.0);
}

#[test]
fn torsion_is_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = common::record(&common::scenario(TORSION, "", ""), tmp.path(), "torsion");
    let o = run(&rec, Effect::Torsion);
    assert_found(&o, Effect::Torsion);
    assert_position_error_falls(&o, 3.0);
}

#[test]
fn backlash_is_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = common::record(&common::scenario(BACKLASH, "", ""), tmp.path(), "play");
    let o = run(&rec, Effect::Backlash);
    assert_found(&o, Effect::Backlash);
    assert_position_error_falls(&o, 2.0);
}

#[test]
fn clock_drift_is_found_added_and_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = common::record(
        &common::scenario(common::PROFILE, "", "[device]\ndrift_ppm = 200.0\n"),
        tmp.path(),
        "drift",
    );
    let o = run(&rec, Effect::ClockDrift);
    assert_found(&o, Effect::ClockDrift);
    let ppm = o.model.clock_drift.unwrap().ppm;
    assert!((ppm - 200.0).abs() < 1.0, "ppm {ppm}");
    let v = (
        o.replay_before.rms_velocity.unwrap(),
        o.replay_after.rms_velocity.unwrap(),
    );
    assert!(v.1 < v.0, "velocity error {v:?}");
}

#[test]
fn a_recording_without_effects_gives_no_significant_candidate() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = common::record(
        &common::scenario(common::PROFILE, "", ""),
        tmp.path(),
        "clean",
    );
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    assert!(d.candidates.is_empty(), "candidates: {:?}", d.candidates);
    assert_eq!(d.verdict, "no significant missing effect");
}

#[test]
fn two_hidden_effects_are_found_in_two_rounds() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.2\nphase = 1.0\n";
    let rec = common::record(&common::scenario(TORSION, ch1, ""), tmp.path(), "both");
    let (_, data) = lab::open(&rec).unwrap();
    let mut model = Model::default();
    let mut found = Vec::new();
    let rms0 = lab::compare(&data, &model).rms;
    for _ in 0..2 {
        let d = lab::diagnose(&data, &model);
        let first = d.candidates[0].effect;
        found.push(first);
        model = lab::add(&data, &model, first).unwrap();
    }
    found.sort();
    assert_eq!(found, [Effect::Eccentricity, Effect::Torsion]);
    let rms2 = lab::compare(&data, &model).rms;
    assert!(rms2 * 5.0 < rms0, "residual {rms0} -> {rms2}");
}

#[test]
fn a_reference_mounted_the_other_way_round_is_followed() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.15\nphase = 0.7\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "ecc",
    );
    let rec = common::mirrored(&rec, tmp.path(), "mirrored");
    let o = run(&rec, Effect::Eccentricity);
    assert_found(&o, Effect::Eccentricity);
    assert_position_error_falls(&o, 3.0);
}

#[test]
fn specific_effects_lead_and_the_table_takes_only_what_they_leave() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.1\nphase = 0.0\n\n[encoders.ch1.line_errors]\nsigma = 0.02\nseed = 5\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "both",
    );
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    let names: Vec<Effect> = d.candidates.iter().map(|c| c.effect).collect();
    assert_eq!(
        names,
        [Effect::Eccentricity, Effect::LineErrors],
        "{:?}",
        d.candidates
    );
    let total: f64 = d.candidates.iter().map(|c| c.explained).sum();
    assert!(total > 0.95 && total <= 1.0 + 1e-9, "explained {total}");
    // With the random pitch errors much larger, the table leads and says what it holds.
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.03\nphase = 0.0\n\n[encoders.ch1.line_errors]\nsigma = 0.08\nseed = 5\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "table",
    );
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    assert_eq!(
        d.candidates[0].effect,
        Effect::LineErrors,
        "{:?}",
        d.candidates
    );
    assert!(
        d.candidates[0].cause.contains("contains eccentricity"),
        "{}",
        d.candidates[0].cause
    );
}
