//! What the writer writes, the reader reads back exactly.

use proptest::prelude::*;
use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta, Recording, RecordingWriter,
    SourceKind, SourceMeta,
};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => any::<f64>().prop_filter("NaN has no equality", |x| !x.is_nan()),
        1 => Just(f64::INFINITY),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE / 3.0),
        2 => -1e3..1e3f64,
    ]
}

fn meta() -> impl Strategy<Value = Meta> {
    (
        1e3..1e9f64,
        1.0..1e5f64,
        (1u32..=u32::MAX, 0u32..4),
        proptest::option::of((1u32..100_000, any::<bool>())),
        prop_oneof![Just(SourceKind::HwSim), Just(SourceKind::Stampd), Just(SourceKind::External)],
        proptest::option::of("[a-z]{1,8}"),
    )
        .prop_map(|(clock_hz, servo_hz, (cpr, skip), ch2, kind, seed)| {
            let mut source = SourceMeta::new(kind);
            if let Some(s) = seed {
                source.extra.insert("seed".into(), s.into());
                let mut nested = toml::Table::new();
                nested.insert("cogging".into(), 0.25.into());
                source.extra.insert("effects".into(), nested.into());
            }
            Meta {
                clock_hz,
                servo_hz,
                ch1: Channel1Meta { counts_per_rev: cpr, skip },
                ch2: ch2
                    .map(|(counts_per_rev, all_edges)| Channel2Meta { counts_per_rev, all_edges }),
                source,
            }
        })
}

fn columns() -> impl Strategy<Value = CycleColumns> {
    (any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>()).prop_map(
        |(ch2, u, estimates, flags, lost)| CycleColumns { ch2, u, estimates, flags, lost },
    )
}

type RawCycle = (u64, u64, i64, Option<i64>, Option<f64>, [Option<f64>; 3], Option<u32>);

fn raw_cycles() -> impl Strategy<Value = Vec<RawCycle>> {
    let opt_f = || proptest::option::of(any_f64());
    proptest::collection::vec(
        (
            0u64..3, // cycle step beyond 1 (0: consecutive)
            0u64..1_000_000,
            any::<i64>(),
            proptest::option::of(any::<i64>()),
            opt_f(),
            [opt_f(), opt_f(), opt_f()],
            proptest::option::of(any::<u32>()),
        ),
        0..40,
    )
}

/// Turns raw rows into cycles the writer must accept: increasing cycle numbers, non-decreasing
/// t, values only in enabled columns.
fn cycles(raw: Vec<RawCycle>, cols: CycleColumns, has_ch2: bool) -> Vec<Cycle> {
    let (mut cycle, mut t) = (0u64, u64::MAX / 2);
    raw.into_iter()
        .enumerate()
        .map(|(i, (gap, dt, ch1, ch2, u, [x, v, a], flags))| {
            cycle += if i == 0 { gap } else { 1 + gap };
            t += dt;
            Cycle {
                cycle,
                t,
                ch1,
                ch2: ch2.filter(|_| cols.ch2 && has_ch2),
                u: u.filter(|_| cols.u),
                x_est: x.filter(|_| cols.estimates),
                v_est: v.filter(|_| cols.estimates),
                a_est: a.filter(|_| cols.estimates),
                flags: flags.filter(|_| cols.flags),
                lost: flags.map(u64::from).filter(|_| cols.lost),
            }
        })
        .collect()
}

/// Random walks per channel that respect each channel's allowed jump.
fn edges(steps: Vec<(u64, bool, i64)>, meta: &Meta) -> Vec<EdgeRow> {
    let (mut t, mut count) = (0u64, [i64::MAX - 1000, -17]);
    let max1 = i64::from(meta.ch1.skip) + 1;
    steps
        .into_iter()
        .map(|(dt, second, step)| {
            t += dt;
            let ch = if second && meta.ch2.is_some() { 2 } else { 1 };
            let max = match (ch, meta.ch2) {
                (1, _) => max1,
                (_, Some(c2)) if c2.all_edges => 1,
                _ => 1000,
            };
            let i = usize::from(ch - 1);
            // Some rows come after lost transitions: any jump, marked.
            let gap = step.abs() > 900;
            count[i] += if gap { -step.abs() } else { step.clamp(-max, max) };
            EdgeRow { t, ch, count: count[i], gap }
        })
        .collect()
}

/// `local` cases, or `PROPTEST_CASES` when set.
fn cases(local: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(local)
}

proptest! {
    // 64 cases in a development run; CI sets more with PROPTEST_CASES (and a fixed seed
    // with PROPTEST_RNG_SEED).
    #![proptest_config(ProptestConfig { cases: cases(64), ..ProptestConfig::default() })]

    #[test]
    fn what_is_written_is_read_back(
        meta in meta(),
        cols in columns(),
        raw in raw_cycles(),
        steps in proptest::collection::vec((0u64..5, any::<bool>(), -1000i64..1000), 0..60),
    ) {
        let tmp = testkit::ram_temp_dir();
        let dir = tmp.path().join("rec");
        let cycles = cycles(raw, cols, meta.ch2.is_some());
        let edges = edges(steps, &meta);
        let mut w = RecordingWriter::create(&dir, &meta, cols).unwrap();
        // Interleave as a logger would.
        let mut e = edges.iter();
        for c in &cycles {
            w.write_cycle(c).unwrap();
            if let Some(e) = e.next() {
                w.write_edge(e).unwrap();
            }
        }
        for e in e {
            w.write_edge(*e).unwrap();
        }
        w.finish().unwrap();

        let rec = Recording::read(&dir).unwrap();
        prop_assert_eq!(&rec.meta, &meta);
        prop_assert_eq!(&rec.edges, &edges);
        prop_assert_eq!(rec.cycles.len(), cycles.len());
        for (got, want) in rec.cycles.iter().zip(&cycles) {
            // Bit-exact floats: -0.0 stays -0.0.
            let bits = |c: &Cycle| [c.u, c.x_est, c.v_est, c.a_est].map(|x| x.map(f64::to_bits));
            prop_assert_eq!(bits(got), bits(want));
            prop_assert_eq!(got, want);
        }
        let marked: Vec<usize> = (0..edges.len()).filter(|&i| edges[i].gap).collect();
        let reported: Vec<usize> = rec.edge_gaps.iter().map(|g| g.index).collect();
        prop_assert_eq!(reported, marked);
        let missing: u64 = rec.gaps.iter().map(|g| g.missing).sum();
        let expected = cycles.last().map_or(0, |c| c.cycle + 1 - cycles.len() as u64);
        prop_assert_eq!(missing, expected);
    }
}

#[test]
fn extreme_values_round_trip() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    let mut meta = Meta::new(
        20e6,
        1e3,
        Channel1Meta { counts_per_rev: 1, skip: u32::MAX },
        SourceKind::Stampd,
    );
    meta.ch2 = Some(Channel2Meta { counts_per_rev: u32::MAX, all_edges: false });
    let mut w = RecordingWriter::create(&dir, &meta, CycleColumns::ALL).unwrap();
    let c = Cycle {
        cycle: u64::MAX - 1,
        t: u64::MAX,
        ch1: i64::MIN,
        ch2: Some(i64::MAX),
        u: Some(f64::NEG_INFINITY),
        x_est: Some(5e-324),
        v_est: Some(f64::MAX),
        a_est: Some(0.1 + 0.2),
        flags: Some(u32::MAX),
        lost: None,
    };
    w.write_cycle(c).unwrap();
    w.write_edge(EdgeRow { t: u64::MAX, ch: 2, count: i64::MIN, gap: false }).unwrap();
    w.write_edge(EdgeRow { t: u64::MAX, ch: 2, count: i64::MAX, gap: false }).unwrap();
    w.finish().unwrap();
    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles, [c]);
    assert_eq!(rec.edges[1].count, i64::MAX);
    assert_eq!(rec.meta, meta);
}

#[test]
fn nan_command_reads_back_as_nan() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    let meta = Meta::new(20e6, 1e3, Channel1Meta { counts_per_rev: 4, skip: 0 }, SourceKind::HwSim);
    let cols = CycleColumns { u: true, ..CycleColumns::NONE };
    let mut w = RecordingWriter::create(&dir, &meta, cols).unwrap();
    w.write_cycle(Cycle { u: Some(f64::NAN), ..Cycle::default() }).unwrap();
    w.finish().unwrap();
    assert!(Recording::read(&dir).unwrap().cycles[0].u.unwrap().is_nan());
}
