//! Same scenario and seed → identical bytes; another seed → another recording (with jitter).

use crate::record_support;

use std::path::Path;

use record_support::record;

const SCENARIO: &str = r#"
servo_hz = 2000.0
duration = 0.05
seed = 11
[plant]
kind = "profile"
[plant.profile]
velocity = 30.0
[[plant.profile.sine]]
velocity_amplitude = 5.0
frequency = 100.0
[encoders.ch1]
lines = 100
mount = "motor"
[encoders.ch1.jitter]
sigma = 2e-7
[encoders.ch1.line_errors]
sigma = 0.02
[encoders.ch2]
lines = 5000
mount = "load"
"#;

fn files(dir: &Path) -> Vec<Vec<u8>> {
    let truth = recording::truth_paths(dir);
    [
        dir.join("meta.toml"),
        dir.join("cycles.csv"),
        dir.join("edges.csv"),
        truth.cycles,
        truth.edges,
    ]
    .iter()
    .map(|p| std::fs::read(p).unwrap())
    .collect()
}

#[test]
fn same_seed_gives_identical_bytes() {
    let a = record(SCENARIO, &[]);
    let b = record(SCENARIO, &[]);
    let (fa, fb) = (files(&a.dir), files(&b.dir));
    assert!(fa[2].len() > 1000, "edges were written");
    assert_eq!(fa, fb);
}

#[test]
fn another_seed_gives_other_edges() {
    let a = record(SCENARIO, &[]);
    let b = record(SCENARIO, &["seed=12"]);
    let (fa, fb) = (files(&a.dir), files(&b.dir));
    assert_ne!(fa[2], fb[2], "edges.csv must differ");
    // The seed is recorded.
    let meta = String::from_utf8(fb[0].clone()).unwrap();
    assert!(meta.contains("seed = 12"), "{meta}");
}

#[test]
fn without_random_effects_the_seed_does_not_matter() {
    let sets = [
        "encoders.ch1.jitter.sigma=0.0",
        "encoders.ch1.line_errors.sigma=0.0",
    ];
    let a = record(SCENARIO, &sets);
    let mut with_seed = sets.to_vec();
    with_seed.push("seed=99");
    let b = record(SCENARIO, &with_seed);
    assert_eq!(files(&a.dir)[2], files(&b.dir)[2]);
}
