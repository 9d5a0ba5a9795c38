//! The in-place Kalman calibration against the truth of a synthetic seed set-up.

use crate::analog_common;

use analog_common::{exact_table, record, synthetic_table_error_bound, Setup};
use lab::analog::{calibrate, verify, AnalogInput, Plant, TableConfig};

#[test]
fn table_and_corrected_position_match_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record(&Setup::default(), dir.path(), "seed");
    let plant = Plant::default();
    let input = AnalogInput::read(&rec, plant.current_per_volt).unwrap();
    let cfg = TableConfig::default();
    let cal = calibrate(&input, &plant, &cfg).unwrap();
    let v = verify(&input, &plant, &cfg, &cal, false).unwrap();
    let exact = exact_table(600);
    let table_error = cal.table.max_difference(&exact);
    let t = v.truth.as_ref().unwrap();
    eprintln!("{}", serde_json::to_string_pretty(&v).unwrap());
    eprintln!(
        "table error vs exact {table_error:.5}; exact table amplitude {:.4}",
        exact.points.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    );
    let bound = synthetic_table_error_bound(&exact);
    assert!(table_error <= bound, "table error {table_error} above the noise bound {bound}");
    assert!(
        t.corrected_error.rms <= t.rough_error.rms / 5.0,
        "{:?} vs {:?}",
        t.corrected_error,
        t.rough_error
    );
    assert!(v.residual_after.max < v.residual_before.max / 3.0);
    assert!(v.velocity_after.rms < v.velocity_before.rms / 2.0);
}
