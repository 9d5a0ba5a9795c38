//! Same scenario and seed → identical bytes; another seed → another recording (with jitter).

use crate::record_support;

use std::path::Path;

use record_support::record;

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
    let a = record("jittered-sine", &[]);
    let b = record("jittered-sine", &[]);
    let (fa, fb) = (files(&a.dir), files(&b.dir));
    assert!(fa[2].len() > 1000, "edges were written");
    assert_eq!(fa, fb);
}

#[test]
fn another_seed_gives_other_edges() {
    let a = record("jittered-sine", &[]);
    let b = record("jittered-sine", &["seed=12"]);
    let (fa, fb) = (files(&a.dir), files(&b.dir));
    assert_ne!(fa[2], fb[2], "edges.csv must differ");
    // The seed is recorded.
    let meta = String::from_utf8(fb[0].clone()).unwrap();
    assert!(meta.contains("seed = 12"), "{meta}");
}

#[test]
fn without_random_effects_the_seed_does_not_matter() {
    let sets = ["encoders.ch1.jitter.sigma=0.0", "encoders.ch1.line_errors.sigma=0.0"];
    let a = record("jittered-sine", &sets);
    let mut with_seed = sets.to_vec();
    with_seed.push("seed=99");
    let b = record("jittered-sine", &with_seed);
    assert_eq!(files(&a.dir)[2], files(&b.dir)[2]);
}
