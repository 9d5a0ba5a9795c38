//! The writer: meta first, whole lines, and refusal of everything the reader refuses.

use crate::common;

use std::path::Path;

use common::{assert_at, writer_in};
use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta, Recording, RecordingError,
    RecordingWriter, SourceKind,
};

fn meta() -> Meta {
    let mut m =
        Meta::new(20e6, 1000.0, Channel1Meta { counts_per_rev: 400, skip: 0 }, SourceKind::HwSim);
    m.source.extra.insert("seed".into(), 42.into());
    m
}

fn cycle(cycle: u64, t: u64) -> Cycle {
    Cycle { cycle, t, ..Cycle::default() }
}

fn lines(path: &Path) -> std::io::Result<Vec<String>> {
    Ok(std::fs::read_to_string(path)?.lines().map(String::from).collect())
}

#[test]
fn create_alone_writes_complete_meta_and_headers() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a/b/rec");
    let cols = CycleColumns { estimates: true, ..CycleColumns::NONE };
    let w = RecordingWriter::create(&dir, &meta(), cols).unwrap();
    // The writer is still open: nothing has been flushed by finish or drop.
    assert_eq!(Meta::read(&dir).unwrap(), meta());
    let text = std::fs::read_to_string(dir.join("meta.toml")).unwrap();
    assert!(text.starts_with("format = \"stampd-recording/1\"\n"), "{text}");
    assert_eq!(lines(&dir.join("cycles.csv")).unwrap(), ["cycle,t,ch1,x_est,v_est,a_est"]);
    assert_eq!(lines(&dir.join("edges.csv")).unwrap(), ["t,ch,count,gap"]);
    let rec = Recording::read(&dir).unwrap();
    assert!(rec.cycles.is_empty() && rec.edges.is_empty());
    assert!(!dir.join(".meta.toml.partial").exists());
    drop(w);
}

#[test]
fn create_refuses_to_overwrite_and_refuses_bad_meta() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    RecordingWriter::create(&dir, &meta(), CycleColumns::NONE).unwrap().finish().unwrap();
    let e = RecordingWriter::create(&dir, &meta(), CycleColumns::NONE).unwrap_err();
    assert!(matches!(e, RecordingError::AlreadyExists { .. }), "{e}");

    let other = tmp.path().join("other");
    let mut bad = meta();
    bad.clock_hz = 0.0;
    let e = RecordingWriter::create(&other, &bad, CycleColumns::NONE).unwrap_err();
    assert!(matches!(e, RecordingError::BadMetaValue { key: "clock_hz", .. }), "{e}");
    let mut bad = meta();
    bad.source.extra.insert("kind".into(), "stampd".into());
    let e = RecordingWriter::create(&other, &bad, CycleColumns::NONE).unwrap_err();
    assert!(matches!(e, RecordingError::BadMetaValue { key: "source.kind", .. }), "{e}");
    assert!(!other.join("meta.toml").exists());
}

#[test]
fn writer_refuses_what_the_reader_refuses_and_stays_usable() {
    let tmp = tempfile::tempdir().unwrap();
    let cols = CycleColumns { u: true, ..CycleColumns::NONE };
    let (dir, mut w) = writer_in(tmp.path(), &meta(), cols);
    w.write_cycle(cycle(0, 100)).unwrap();

    let e = w.write_cycle(cycle(1, 99)).unwrap_err();
    assert!(matches!(e, RecordingError::TimeDecreasing { .. }), "{e}");
    assert_at(&e, "cycles.csv", Some(3));
    let e = w.write_cycle(cycle(0, 200)).unwrap_err();
    assert!(matches!(e, RecordingError::CycleOrder { .. }), "{e}");
    let e = w.write_cycle(Cycle { x_est: Some(1.0), ..cycle(1, 200) }).unwrap_err();
    assert!(matches!(e, RecordingError::ColumnNotEnabled { column: "x_est", .. }), "{e}");
    let e = w.write_cycle(Cycle { ch2: Some(1), ..cycle(1, 200) }).unwrap_err();
    assert!(matches!(e, RecordingError::ColumnNotEnabled { column: "ch2", .. }), "{e}");
    // A gap is fine.
    w.write_cycle(Cycle { u: Some(1.5), ..cycle(3, 200) }).unwrap();

    w.write_edge(EdgeRow { t: 10, ch: 1, count: 0, gap: false }).unwrap();
    let e = w.write_edge(EdgeRow { t: 9, ch: 1, count: 1, gap: false }).unwrap_err();
    assert!(matches!(e, RecordingError::TimeDecreasing { .. }), "{e}");
    assert_at(&e, "edges.csv", Some(3));
    let e = w.write_edge(EdgeRow { t: 11, ch: 1, count: 2, gap: false }).unwrap_err();
    assert!(matches!(e, RecordingError::CountJump { .. }), "{e}");
    let e = w.write_edge(EdgeRow { t: 11, ch: 2, count: 0, gap: false }).unwrap_err();
    assert!(matches!(e, RecordingError::UnknownChannel { ch: 2, .. }), "{e}");
    let e = w.write_edge(EdgeRow { t: 11, ch: 0, count: 0, gap: false }).unwrap_err();
    assert!(matches!(e, RecordingError::UnknownChannel { ch: 0, .. }), "{e}");
    w.write_edge(EdgeRow { t: 11, ch: 1, count: -1, gap: false }).unwrap();
    w.finish().unwrap();

    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles.iter().map(|c| c.cycle).collect::<Vec<_>>(), [0, 3]);
    assert_eq!(rec.cycles[1].u, Some(1.5));
    assert_eq!(rec.gaps.len(), 1);
    assert_eq!(rec.edges.iter().map(|e| e.count).collect::<Vec<_>>(), [0, -1]);
}

#[test]
fn ch2_needs_meta_ch2() {
    let tmp = tempfile::tempdir().unwrap();
    let mut m = meta();
    let cols = CycleColumns { ch2: true, ..CycleColumns::NONE };
    let mut w = RecordingWriter::create(&tmp.path().join("a"), &m, cols).unwrap();
    let e = w.write_cycle(Cycle { ch2: Some(3), ..cycle(0, 1) }).unwrap_err();
    assert!(matches!(e, RecordingError::UnknownChannel { column: "ch2", .. }), "{e}");
    w.write_cycle(cycle(0, 1)).unwrap(); // an empty ch2 cell is fine

    m.ch2 = Some(Channel2Meta { counts_per_rev: 100, all_edges: true });
    let dir = tmp.path().join("b");
    let mut w = RecordingWriter::create(&dir, &m, cols).unwrap();
    w.write_cycle(Cycle { ch2: Some(3), ..cycle(0, 1) }).unwrap();
    w.write_edge(EdgeRow { t: 1, ch: 2, count: 3, gap: false }).unwrap();
    assert!(w.write_edge(EdgeRow { t: 1, ch: 2, count: 5, gap: false }).is_err());
    w.finish().unwrap();
    assert_eq!(Recording::read(&dir).unwrap().cycles[0].ch2, Some(3));
}

/// A killed writer (no `finish`, no `Drop`) leaves only whole rows: the strict reader accepts
/// the file and finds a prefix of what was written.
#[test]
fn a_killed_writer_leaves_whole_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, mut w) = writer_in(tmp.path(), &meta(), CycleColumns::ALL);
    let n = 5_000u64; // several buffers' worth
    for k in 0..n {
        let c = Cycle {
            u: Some(k as f64 / 3.0),
            x_est: Some(-(k as f64) / 7.0),
            flags: Some(1),
            ..cycle(k, k * 20_000)
        };
        w.write_cycle(c).unwrap();
        w.write_edge(EdgeRow { t: k * 20_000, ch: 1, count: (k % 2) as i64, gap: false }).unwrap();
    }
    std::mem::forget(w);
    let rec = Recording::read(&dir).unwrap();
    let got = rec.cycles.len() as u64;
    assert!(got > 0 && got < n, "expected a strict prefix, got {got}");
    assert_eq!(rec.cycles.last().unwrap().cycle, got - 1);
    assert_eq!(rec.cycles.last().unwrap().u, Some((got - 1) as f64 / 3.0));
    assert!(rec.gaps.is_empty());
}

/// A way to hand the written rows to the OS.
type HandOver = fn(&mut RecordingWriter) -> Result<(), RecordingError>;

#[test]
fn flush_and_sync_make_every_row_visible() {
    let hand_overs: [HandOver; 2] = [RecordingWriter::flush, RecordingWriter::sync];
    for hand_over in hand_overs {
        let tmp = tempfile::tempdir().unwrap();
        let (dir, mut w) = writer_in(tmp.path(), &meta(), CycleColumns::NONE);
        for k in 0..10 {
            w.write_cycle(cycle(k, k)).unwrap();
            w.write_edge(EdgeRow::new(k, 1, (k % 2) as i64)).unwrap();
        }
        hand_over(&mut w).unwrap();
        let rec = Recording::read(&dir).unwrap();
        assert_eq!((rec.cycles.len(), rec.edges.len()), (10, 10));
        std::mem::forget(w);
    }
}

/// The buffer is 64 KiB per file and never grows: at no point does the writer hold more
/// than 64 KiB of rows the OS has not seen (what a killed writer can lose).
#[test]
fn a_writer_holds_back_at_most_its_64_kib_buffer() {
    let tmp = tempfile::tempdir().unwrap();
    let row = |k: u64| Cycle {
        u: Some(k as f64 / 3.0),
        x_est: Some(-(k as f64) / 7.0),
        flags: Some(1),
        ..cycle(k, k * 20_000)
    };
    let n = 8_000u64; // several buffers' worth
                      // Where each row ends in the finished file.
    let reference = tmp.path().join("reference");
    let mut w = RecordingWriter::create(&reference, &meta(), CycleColumns::ALL).unwrap();
    for k in 0..n {
        w.write_cycle(row(k)).unwrap();
    }
    w.finish().unwrap();
    let bytes = std::fs::read(reference.join("cycles.csv")).unwrap();
    let ends: Vec<u64> =
        (0..bytes.len()).filter(|&i| bytes[i] == b'\n').map(|i| i as u64 + 1).collect();
    assert_eq!(ends.len() as u64, n + 1, "header and {n} rows");
    assert!(ends[n as usize] > 3 * 64 * 1024, "{} bytes", ends[n as usize]);

    let (dir, mut w) = writer_in(tmp.path(), &meta(), CycleColumns::ALL);
    let cycles = dir.join("cycles.csv");
    for k in 0..n {
        w.write_cycle(row(k)).unwrap();
        let written = ends[k as usize + 1];
        let seen = std::fs::metadata(&cycles).unwrap().len();
        assert!(
            written - seen <= 64 * 1024,
            "row {k}: {written} bytes written, {seen} handed to the OS"
        );
    }
    w.finish().unwrap();
}

#[test]
fn a_dropped_writer_keeps_its_rows_and_reports_its_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let cols = CycleColumns { u: true, ..CycleColumns::NONE };
    let (dir, mut w) = writer_in(tmp.path(), &meta(), cols);
    assert_eq!(w.columns(), cols);
    for k in 0..10 {
        w.write_cycle(Cycle { u: Some(0.5), ..cycle(k, k) }).unwrap();
    }
    drop(w);
    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles.len(), 10);
    assert_eq!(rec.meta.source.kind.to_string(), "hw-sim");
}
