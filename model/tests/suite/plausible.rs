//! Models are physical: every parameter outside its plausible range is refused with the file,
//! the line and the key; a generated corpus of models and of arbitrary text never panics.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use model::{Model, ModelError};
use proptest::prelude::*;

const HEAD: &str = "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\n";

/// The error of loading `body` (after [`HEAD`]) for a 400-count encoder at 1 kHz.
fn refusal(body: &str) -> (String, ModelError) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.toml");
    std::fs::write(&path, format!("{HEAD}{body}")).unwrap();
    let e = Model::load_for(&path, 400, 1000.0, "the recording").unwrap_err();
    (e.to_string(), e)
}

fn assert_refused(body: &str, key: &str, line: usize) {
    let (text, e) = refusal(body);
    match e {
        ModelError::Invalid { line: l, key: k, .. } => {
            assert_eq!((l, k.as_str()), (line, key), "{text}");
        }
        other => panic!("not an Invalid error: {other}"),
    }
    assert!(text.contains(&format!("m.toml:{line}: `{key}`")), "{text}");
}

#[test]
fn a_torsion_of_1e300_counts_per_volt_is_refused() {
    assert_refused("[torsion]\ncounts_per_volt = 1e300\n", "torsion.counts_per_volt", 4);
    let (text, _) = refusal("[torsion]\ncounts_per_volt = 1e300\n");
    assert!(text.contains("more than a revolution"), "{text}");
}

#[test]
fn a_delay_of_1e10_seconds_is_refused() {
    assert_refused("[delay]\nseconds = 1e10\n", "delay.seconds", 4);
    let (text, _) = refusal("[delay]\nseconds = 1e10\n");
    assert!(text.contains("servo cycle (0.001 s at 1000 Hz)"), "{text}");
    // Just under a cycle is accepted.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.toml");
    std::fs::write(&path, format!("{HEAD}[delay]\nseconds = 9e-4\n")).unwrap();
    Model::load_for(&path, 400, 1000.0, "the recording").unwrap();
}

#[test]
fn every_range_is_enforced() {
    let cases = [
        ("[eccentricity]\namplitude = 64.0\nphase = 0.0\n", "eccentricity.amplitude"),
        ("[quadrature_phase]\noffsets = [0.5, 0.0, 0.0, -0.5]\n", "quadrature_phase.offsets"),
        ("[torsion]\ncounts_per_acceleration = 1.0\n", "torsion.counts_per_acceleration"),
        ("[torsion]\ncounts_per_velocity = 0.002\n", "torsion.counts_per_velocity"),
        ("[backlash]\ngap = 401.0\n", "backlash.gap"),
        ("[backlash]\ngap = 1.0\nlag_s = 2.0\n", "backlash.lag_s"),
        ("[clock_drift]\nppm = 1e6\n", "clock_drift.ppm"),
        ("reference_offset = 1e17\n", "reference_offset"),
    ];
    for (body, key) in cases {
        let (text, e) = refusal(body);
        assert!(
            matches!(&e, ModelError::Invalid { key: k, line, .. } if k == key && *line > 0),
            "{body}: {text}"
        );
    }
}

#[test]
fn negative_amplitudes_and_lags_are_refused_with_their_own_reason() {
    let cases = [
        ("[eccentricity]\namplitude = -0.1\nphase = 0.0\n", "eccentricity.amplitude", 4, "phase"),
        ("[backlash]\ngap = 1.0\nlag_s = -0.01\n", "backlash.lag_s", 5, "must be ≥ 0 s"),
    ];
    for (body, key, line, reason) in cases {
        assert_refused(body, key, line);
        let (text, _) = refusal(body);
        assert!(text.contains(reason), "{text}");
    }
}

#[test]
fn non_finite_values_are_refused_with_their_line() {
    let (text, _) = refusal("[eccentricity]\namplitude = 0.1\nphase = nan\n");
    assert!(text.contains("m.toml:5: `eccentricity.phase`"), "{text}");
}

#[test]
fn a_model_parsed_alone_is_checked_against_its_own_resolution() {
    let text = format!("{HEAD}[backlash]\ngap = 500.0\n");
    let e = Model::parse(&text, Path::new("m.toml")).unwrap_err().to_string();
    assert!(e.starts_with("m.toml:4: `backlash.gap`"), "{e}");
    // Without a counts_per_rev only the largest resolution bounds it.
    let ok = "format = \"stamp-lab-model/1\"\n[backlash]\ngap = 500.0\n";
    Model::parse(ok, Path::new("m.toml")).unwrap();
}

/// A value, often extreme.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        (-1e3f64..1e3).prop_map(|v| format!("{v:e}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e300".to_string()),
        Just("\"text\"".to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
    ]
}

/// A model file from the real keys with generated values (and sometimes a wrong one).
fn model_text() -> impl Strategy<Value = String> {
    let keys = [
        ("", "counts_per_rev"),
        ("", "reference_offset"),
        ("eccentricity", "amplitude"),
        ("eccentricity", "phase"),
        ("delay", "seconds"),
        ("torsion", "counts_per_volt"),
        ("torsion", "counts_per_acceleration"),
        ("torsion", "counts_per_velocity"),
        ("backlash", "gap"),
        ("backlash", "lag_s"),
        ("clock_drift", "ppm"),
        ("quadrature_phase", "offsets"),
        ("line_errors", "offsets"),
        ("delay", "unknown"),
    ];
    prop::collection::vec((0..keys.len(), value(), 0usize..5), 0..12).prop_map(move |entries| {
        let mut top = String::from("format = \"stamp-lab-model/1\"\n");
        let mut tables: Vec<(&str, String)> = Vec::new();
        for (k, v, n) in entries {
            let (table, key) = keys[k];
            let v = if key == "offsets" { format!("[{}]", vec![v; n].join(", ")) } else { v };
            let line = format!("{key} = {v}\n");
            if table.is_empty() {
                top.push_str(&line);
            } else if let Some(t) = tables.iter_mut().find(|t| t.0 == table) {
                t.1.push_str(&line);
            } else {
                tables.push((table, line));
            }
        }
        for (t, body) in tables {
            top.push_str(&format!("[{t}]\n{body}"));
        }
        top
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn generated_models_never_panic(text in model_text(), cpr in 1u32..5000, hz in 1.0f64..1e5) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        std::fs::write(&path, &text).unwrap();
        match Model::load_for(&path, cpr, hz, "the recording") {
            Ok(m) => {
                // An accepted model gives finite corrections.
                if let Ok(t) = m.correction_terms(cpr) {
                    prop_assert!(t.edges.iter().all(|v| v.is_finite()));
                    prop_assert!(t.delay_s.abs() <= 1.0 / hz);
                    prop_assert!(t.per_volt.is_finite() && t.half_gap.is_finite());
                }
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.starts_with(&path.display().to_string()), "{}", msg);
                prop_assert!(msg.len() < 1000, "{}", msg);
            }
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        let _ = Model::parse(&text, Path::new("m.toml"));
        let _ = model::Table::parse(&text, Path::new("t.toml"));
    }
}
