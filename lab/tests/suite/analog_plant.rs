//! The plant is a model too: a hidden Coulomb friction found from the smoother's disturbance
//! (no channel 2), fitted, and the table and estimate improve; the clean plant shows nothing.

use crate::analog_common;

use analog_common::{record, Setup};
use lab::analog::{
    add_plant, calibrate, diagnose_plant, physical_table, verify, AnalogInput, Plant,
    PlantDiagnosis, PlantEffect, TableConfig,
};

/// The recording of `setup` (named `name`) read with `plant`'s drive, and the plant's
/// diagnosis on it (printed).
fn diagnosed(setup: &Setup, name: &str, plant: &Plant) -> (AnalogInput, PlantDiagnosis) {
    let dir = tempfile::tempdir().unwrap();
    let rec = record(setup, dir.path(), name);
    let input = AnalogInput::read(&rec, plant.current_per_volt).unwrap();
    let d = diagnose_plant(&input, plant, &TableConfig::default()).unwrap();
    eprintln!("{}", d.text());
    (input, d)
}

/// 0.1 mN·m: about 6 % of the peak drive torque (33 mA · 0.053 N·m/A).
const COULOMB: f64 = 0.0001;

#[test]
fn hidden_coulomb_friction_is_found_and_fitted() {
    let plant = Plant::default();
    let cfg = TableConfig::default();
    let (input, d) = diagnosed(&Setup { coulomb: COULOMB, ..Setup::default() }, "coulomb", &plant);
    let best = d.best().expect("a significant missing plant effect");
    assert_eq!(best.effect, PlantEffect::Coulomb, "{}", d.text());

    let fitted = add_plant(&input, &plant, PlantEffect::Coulomb, &cfg).unwrap();
    eprintln!("fitted coulomb {:.5}", fitted.coulomb);
    assert!((fitted.coulomb - COULOMB).abs() < 0.2 * COULOMB, "fitted {}", fitted.coulomb);

    // The truth through the same table pipeline: what is left is the smoother's error.
    let exact = physical_table(input.truth.as_ref().unwrap(), &input.tau_a(), 1000, &cfg).unwrap();
    let before = calibrate(&input, &plant, &cfg).unwrap();
    let after = calibrate(&input, &fitted, &cfg).unwrap();
    let (vb, va) = (
        verify(&input, &plant, &cfg, &before, false).unwrap(),
        verify(&input, &fitted, &cfg, &after, false).unwrap(),
    );
    let (eb, ea) = (before.table.max_difference(&exact), after.table.max_difference(&exact));
    let (tb, ta) = (vb.truth.unwrap(), va.truth.unwrap());
    eprintln!(
        "table error {eb:.5} -> {ea:.5}; corrected rms {:.5} -> {:.5}; smoothed rms {:.5} -> {:.5}",
        tb.corrected_error.rms,
        ta.corrected_error.rms,
        tb.smoothed_error.rms,
        ta.smoothed_error.rms
    );
    assert!(ea < eb, "table error {eb} -> {ea}");
    assert!(ta.smoothed_error.rms < tb.smoothed_error.rms);
    // The corrected position's error is the table pipeline's (moving average, 15 terms),
    // already far below the smoother's: it must not get worse.
    assert!(ta.corrected_error.rms <= tb.corrected_error.rms * 1.02);
    let after_d = diagnose_plant(&input, &fitted, &cfg).unwrap();
    assert!(
        after_d.disturbance_rms < d.disturbance_rms / 3.0,
        "{} -> {}",
        d.disturbance_rms,
        after_d.disturbance_rms
    );

    // With the friction in the plant nothing significant is left.
    let again = diagnose_plant(&input, &fitted, &cfg).unwrap();
    assert!(again.best().is_none(), "{}", again.text());
}

#[test]
fn a_clean_plant_shows_no_missing_effect() {
    let (_, d) = diagnosed(&Setup::default(), "clean", &Plant::default());
    assert!(d.best().is_none(), "{}", d.text());
}

#[test]
fn a_wrong_torque_constant_is_named_with_its_ambiguity() {
    let plant = Plant { k_t: 0.053 * 0.7, ..Plant::default() };
    let (input, d) = diagnosed(&Setup::default(), "kt", &plant);
    let best = d.best().expect("significant");
    assert_eq!(best.effect, PlantEffect::TorqueRatio, "{}", d.text());
    assert!(best.ambiguity.as_deref().unwrap().contains("K_T/J"));
    let fitted =
        add_plant(&input, &plant, PlantEffect::TorqueRatio, &TableConfig::default()).unwrap();
    assert!((fitted.k_t / fitted.j - 0.053 / 0.00092).abs() < 0.05 * 0.053 / 0.00092, "{fitted:?}");
}

/// A once-per-revolution torque ripple on a run over several revolutions: found as cogging
/// of order 1, and diagnose says that an eccentric disk would look the same.
#[test]
fn once_per_revolution_ripple_is_named_with_the_eccentricity_ambiguity() {
    let setup = Setup {
        initial_velocity: 6.0,
        ripple: 0.0002,
        samples: 4000,
        command_scale: 0.3,
        ..Setup::default()
    };
    let plant = Plant::default();
    let (input, d) = diagnosed(&setup, "ripple", &plant);
    let best = d.best().expect("significant");
    assert_eq!((best.effect, best.order), (PlantEffect::Cogging, 1), "{}", d.text());
    assert!(best.ambiguity.as_deref().unwrap().contains("eccentric"), "{}", d.text());
    let fitted = add_plant(&input, &plant, PlantEffect::Cogging, &TableConfig::default()).unwrap();
    assert_eq!(fitted.cogging.order, 1);
    assert!((fitted.cogging.amplitude - 0.0002).abs() < 0.2 * 0.0002, "{:?}", fitted.cogging);
}
