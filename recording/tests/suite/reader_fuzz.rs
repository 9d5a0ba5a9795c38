//! Property test over the reader: a valid recording with one of its files mutated (bytes
//! replaced, inserted or cut, a cell blown up to a long run) is read or refused, never a
//! panic, and a refusal names the file and stays short (quotes are excerpts).
//!
//! Cases: `STAMPD_FUZZ_CASES` (default 256); see `docs/fuzzing.md` for a longer run.

use crate::common;

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};
use recording::Recording;

fn config() -> Config {
    Config {
        cases: testkit::fuzz_cases(256),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

#[derive(Clone, Debug)]
enum Edit {
    Replace(usize, Vec<u8>),
    Insert(usize, Vec<u8>),
    Cut(usize),
    Blow(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let bytes = prop::collection::vec(
        prop_oneof![any::<u8>(), prop::sample::select(b",\n\r\"-.eE0123456789 ".to_vec())],
        1..8,
    );
    prop_oneof![
        (any::<usize>(), bytes.clone()).prop_map(|(at, b)| Edit::Replace(at, b)),
        (any::<usize>(), bytes).prop_map(|(at, b)| Edit::Insert(at, b)),
        any::<usize>().prop_map(Edit::Cut),
        (any::<usize>(), 1usize..100_000).prop_map(|(at, n)| Edit::Blow(at, n)),
    ]
}

fn apply(text: &str, e: &Edit) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    let at = |i: usize| i % (b.len() + 1);
    match e {
        Edit::Replace(i, bytes) => {
            let i = at(*i).min(b.len().saturating_sub(1));
            let end = (i + bytes.len()).min(b.len());
            b.splice(i..end, bytes.iter().copied());
        }
        Edit::Insert(i, bytes) => {
            let i = at(*i);
            b.splice(i..i, bytes.iter().copied());
        }
        Edit::Cut(i) => b.truncate(at(*i)),
        Edit::Blow(i, n) => {
            let i = at(*i);
            b.splice(i..i, std::iter::repeat_n(b'7', *n));
        }
    }
    b
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn a_mutated_recording_is_read_or_refused_shortly(which in 0usize..3, e in edit()) {
        let tmp = testkit::ram_temp_dir();
        let dir = common::raw(tmp.path(), Some(common::META), Some(common::CYCLES), Some(common::EDGES)).unwrap();
        let (name, text) = [("meta.toml", common::META), ("cycles.csv", common::CYCLES), ("edges.csv", common::EDGES)][which];
        std::fs::write(dir.join(name), apply(text, &e)).unwrap();
        if let Err(err) = Recording::read(&dir) {
            let m = err.to_string();
            prop_assert!(m.len() <= 1024, "{} bytes: {}", m.len(), m);
            prop_assert!(m.contains(name) || m.contains("meta.toml"), "{}", m);
        }
    }
}
