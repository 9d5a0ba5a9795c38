//! The simulator's truth beside a recording.

use crate::common;

use std::path::{Path, PathBuf};

use common::assert_at;
use recording::{truth_paths, RecordingError, Truth, TruthCycle, TruthEdge, TruthWriter};

#[test]
fn truth_lives_beside_the_recording() {
    let p = truth_paths(Path::new("/data/run1"));
    assert_eq!(p.cycles, PathBuf::from("/data/run1.truth.csv"));
    assert_eq!(p.edges, PathBuf::from("/data/run1.truth-edges.csv"));
    assert_eq!(truth_paths(Path::new("/data/run1/")), p);
    assert_eq!(truth_paths(Path::new("run1")).cycles, PathBuf::from("run1.truth.csv"));
    // `.` is resolved so the files still land beside, not inside, the directory.
    let cwd = std::env::current_dir().unwrap();
    let mut want = cwd.clone().into_os_string();
    want.push(".truth.csv");
    assert_eq!(truth_paths(Path::new(".")).cycles, PathBuf::from(want));
}

#[test]
fn truth_round_trips_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("rec");
    let cycles = [
        TruthCycle { cycle: 0, t: 10, x_true: 0.1 + 0.2, x2_true: Some(-1e-300) },
        TruthCycle { cycle: 2, t: 10, x_true: -7.0, x2_true: None },
    ];
    let edges = [
        TruthEdge { t: 5, ch: 1, count: 1, x_true: 0.5000000000000001 },
        TruthEdge { t: 5, ch: 2, count: -9, x_true: -9.5 },
    ];
    let mut w = TruthWriter::create(&rec).unwrap();
    for c in cycles {
        w.write_cycle(c).unwrap();
    }
    for e in &edges {
        w.write_edge(e).unwrap();
    }
    w.finish().unwrap();
    assert!(!rec.exists(), "truth must not create the recording directory");
    let truth = Truth::read(&rec).unwrap();
    assert_eq!(truth.cycles, cycles);
    assert_eq!(truth.edges, edges);
    assert_eq!(truth.edges_of(2).count(), 1);
}

#[test]
fn truth_writer_refuses_disorder_and_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("rec");
    let mut w = TruthWriter::create(&rec).unwrap();
    w.write_cycle(TruthCycle { cycle: 1, t: 10, ..TruthCycle::default() }).unwrap();
    let e = w.write_cycle(TruthCycle { cycle: 1, t: 11, ..TruthCycle::default() }).unwrap_err();
    assert!(matches!(e, RecordingError::CycleOrder { .. }), "{e}");
    assert_at(&e, "rec.truth.csv", Some(3));
    w.write_edge(TruthEdge { t: 4, ch: 1, ..TruthEdge::default() }).unwrap();
    let e = w.write_edge(TruthEdge { t: 3, ch: 1, ..TruthEdge::default() }).unwrap_err();
    assert!(matches!(e, RecordingError::TimeDecreasing { .. }), "{e}");
    let e = w.write_edge(TruthEdge { t: 5, ch: 3, ..TruthEdge::default() }).unwrap_err();
    assert!(matches!(e, RecordingError::UnknownChannel { ch: 3, .. }), "{e}");
    w.finish().unwrap();
    let e = TruthWriter::create(&rec).unwrap_err();
    assert!(matches!(e, RecordingError::AlreadyExists { .. }), "{e}");
}

#[test]
fn truth_read_errors_name_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("rec");
    let p = truth_paths(&rec);
    let e = Truth::read(&rec).unwrap_err();
    assert!(matches!(e, RecordingError::MissingFile { .. }), "{e}");
    assert_at(&e, "rec.truth.csv", None);

    std::fs::write(&p.cycles, "t,cycle,x_true,extra\n1,0,0.5,a\n2,1,zz,b\n").unwrap();
    std::fs::write(&p.edges, "t,ch,count,x_true\n").unwrap();
    let e = Truth::read(&rec).unwrap_err();
    assert!(matches!(e, RecordingError::Malformed { column: "x_true", .. }), "{e}");
    assert_at(&e, "rec.truth.csv", Some(3));

    std::fs::write(&p.cycles, "cycle,t,x_true\n0,1,0.5\n").unwrap();
    std::fs::write(&p.edges, "t,ch,x_true\n1,1,0.5\n").unwrap();
    let e = Truth::read(&rec).unwrap_err();
    assert!(matches!(e, RecordingError::MissingColumn { column: "count", .. }), "{e}");
    assert_at(&e, "rec.truth-edges.csv", Some(1));

    std::fs::write(&p.edges, "t,ch,count,x_true\n1,1,0,0.5\n2,1,1,1.").unwrap();
    let e = Truth::read(&rec).unwrap_err();
    assert!(matches!(e, RecordingError::Truncated { .. }), "{e}");
    assert_at(&e, "rec.truth-edges.csv", Some(3));
    let (truth, dropped) = Truth::read_lenient(&rec).unwrap();
    assert_eq!((truth.cycles.len(), truth.edges.len(), dropped.len()), (1, 1, 1));
    assert_eq!(truth.cycles[0].x2_true, None);
}

#[test]
fn truth_flush_creates_parents_and_each_channel_has_its_own_edges() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("runs/day1/rec"); // neither runs/ nor day1/ exists
    let mut w = TruthWriter::create(&rec).unwrap();
    let cycle = TruthCycle { cycle: 0, t: 10, x_true: 0.25, x2_true: None };
    w.write_cycle(cycle).unwrap();
    let edges = [(1, 1, 0), (2, 2, 5), (3, 2, 6)].map(|(t, ch, count)| TruthEdge {
        t,
        ch,
        count,
        x_true: count as f64 - 0.5,
    });
    for e in &edges {
        w.write_edge(e).unwrap();
    }
    // Visible after flush, while the writer is open.
    w.flush().unwrap();
    let truth = Truth::read(&rec).unwrap();
    assert_eq!(truth.cycles, [cycle]);
    assert_eq!(truth.edges, edges);
    assert_eq!(truth.edges_of(1).map(|e| e.t).collect::<Vec<_>>(), [1]);
    assert_eq!(truth.edges_of(2).map(|e| e.t).collect::<Vec<_>>(), [2, 3]);
    w.finish().unwrap();
}
