//! Property test over the model reader: a model with most effects, one value replaced by a
//! generated one (any type, the edges of every range), or arbitrary text, is loaded or
//! refused: never a panic; a refusal names the file and stays short; a loaded model's
//! correction terms are computed or refused without a panic.
//!
//! Cases: `STAMPD_FUZZ_CASES` (default 256); see `docs/fuzzing.md` for a longer run.

use std::path::Path;

use model::Model;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};

const FULL: &str =
    "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\nreference_offset = -0.012\n\
[eccentricity]\namplitude = 0.1\nphase = 0.7\n\
[torsion]\ncounts_per_volt = 51.1\ncounts_per_acceleration = 0.0\ncounts_per_velocity = 0.00054\n\
[clock_drift]\nppm = 100.0\n\
[delay]\nseconds = 2e-6\n\
[backlash]\ngap = 0.2\nlag_s = 0.01\n\
[quadrature_phase]\noffsets = [0.01, -0.01, 0.02, -0.02]\n";

fn config() -> Config {
    Config {
        cases: testkit::fuzz_cases(256),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(testkit::toml_float),
        prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            5e-324,
            1e300,
            1e10,
            -1.0,
            0.0,
            0.5,
            1.0
        ])
        .prop_map(testkit::toml_float),
        any::<i64>().prop_map(|v| v.to_string()),
        prop::sample::select(vec![0i64, 1, 3, 4, 400, 1 << 20, 1 << 40, i64::MAX, -1])
            .prop_map(|v| v.to_string()),
        (0usize..2000).prop_map(|n| format!("[{}]", vec!["0.01"; n].join(", "))),
        (0usize..2000).prop_map(|n| format!("\"{}\"", "m".repeat(n))),
        any::<bool>().prop_map(|b| b.to_string()),
    ]
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match Model::parse(text, Path::new("fuzz-model.toml")) {
        Err(e) => {
            let m = e.to_string();
            prop_assert!(m.len() <= 2048, "{} bytes: {}", m.len(), m);
            prop_assert!(m.contains("fuzz-model.toml"), "{}", m);
        }
        Ok(model) => {
            for cpr in [4u32, 400, 20_000] {
                let _ = model.correction_terms(cpr);
            }
        }
    }
    Ok(())
}

/// The model the mutations start from is valid (so a mutation is what gets refused).
#[test]
fn the_full_model_parses() {
    assert!(Model::parse(FULL, Path::new("full.toml")).is_ok());
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn a_mutated_model_is_loaded_or_refused_shortly(line in any::<prop::sample::Index>(), v in value()) {
        let lines: Vec<&str> = FULL.lines().collect();
        let values: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
        let at = *line.get(&values);
        let key = lines[at].split(" = ").next().unwrap_or_default();
        let mut mutated: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        mutated[at] = format!("{key} = {v}");
        check(&mutated.join("\n"))?;
    }

    #[test]
    fn arbitrary_text_is_refused_shortly(text in any::<String>()) {
        check(&text)?;
    }
}
