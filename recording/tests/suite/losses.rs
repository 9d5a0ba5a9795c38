//! "Losses are marked, never hidden": the `gap` column of `edges.csv`, the `lost` column of
//! `cycles.csv`, the gap reports, and the writer's refusal to scatter files into an existing
//! directory. Old recordings (without the new columns) read as before.

use crate::common;

use common::{assert_at, raw, read, writer_in, CYCLES, EDGES, META};
use recording::{
    Channel1Meta, Cycle, CycleColumns, EdgeGap, EdgeRow, Meta, Recording, RecordingError,
    RecordingWriter, SourceKind, TruthWriter,
};

fn meta() -> Meta {
    Meta::new(20e6, 1000.0, Channel1Meta { counts_per_rev: 400, skip: 0 }, SourceKind::External)
}

#[test]
fn a_row_marked_gap_may_jump_and_has_no_position() {
    let edges = "t,ch,count,gap\n50,1,1,0\n60,1,2,\n900,1,40,1\n950,1,41,0\n";
    let rec = read(CYCLES, edges).unwrap();
    let gaps: Vec<bool> = rec.edges.iter().map(|e| e.gap).collect();
    assert_eq!(gaps, [false, false, true, false]);
    let pos: Vec<Option<f64>> = rec.edge_positions(1).iter().map(|p| p.position).collect();
    assert_eq!(pos, [None, Some(1.5), None, Some(40.5)]);
    assert_eq!(
        rec.edge_gaps,
        [EdgeGap { ch: 1, index: 2, line: 4, before: Some((60, 2)), after: (900, 40) }]
    );
    assert_eq!(rec.edge_gaps[0].min_lost(), 37);
    assert_eq!(rec.edge_gaps[0].ticks(), Some(840));
    let report = rec.gap_report();
    assert_eq!(report.len(), 1);
    assert!(report[0].starts_with("edges.csv:4: channel 1 lost transitions"), "{report:?}");
}

#[test]
fn the_same_jump_without_gap_is_refused_naming_the_line() {
    let edges = "t,ch,count,gap\n50,1,1,0\n60,1,2,0\n900,1,40,0\n";
    let e = read(CYCLES, edges).unwrap_err();
    assert!(matches!(e, RecordingError::CountJump { .. }), "{e}");
    assert_at(&e, "edges.csv", Some(4));
}

#[test]
fn a_gap_cell_other_than_0_1_or_empty_is_malformed() {
    let edges = "t,ch,count,gap\n50,1,1,yes\n";
    let e = read(CYCLES, edges).unwrap_err();
    assert!(matches!(e, RecordingError::Malformed { column: "gap", .. }), "{e}");
    assert_at(&e, "edges.csv", Some(2));
}

#[test]
fn old_recordings_without_the_new_columns_read_as_before() {
    let rec = read(CYCLES, EDGES).unwrap();
    assert!(rec.edges.iter().all(|e| !e.gap));
    assert!(rec.cycles.iter().all(|c| c.lost.is_none()));
    assert!(rec.edge_gaps.is_empty() && rec.gaps.is_empty());
    assert!(rec.gap_report().is_empty());
    assert_eq!(rec.edges[1], EdgeRow::new(60, 1, 0));
}

#[test]
fn lost_and_gap_round_trip_through_the_writer() {
    let tmp = tempfile::tempdir().unwrap();
    let cols = CycleColumns { lost: true, ..CycleColumns::NONE };
    let (dir, mut w) = writer_in(tmp.path(), &meta(), cols);
    w.write_edge(EdgeRow::new(10, 1, 0)).unwrap();
    w.write_edge(EdgeRow::new(20, 1, 1)).unwrap();
    // Without the mark the writer refuses the jump (the reader would), with it it accepts.
    assert!(w.write_edge(EdgeRow::new(30, 1, 9)).is_err());
    w.write_edge(EdgeRow::after_gap(30, 1, 9)).unwrap();
    w.write_cycle(Cycle { cycle: 0, t: 40, ch1: 9, lost: Some(7), ..Cycle::default() }).unwrap();
    w.write_cycle(Cycle { cycle: 3, t: 80, ch1: 9, ..Cycle::default() }).unwrap();
    w.finish().unwrap();
    let text = std::fs::read_to_string(dir.join("cycles.csv")).unwrap();
    assert_eq!(text, "cycle,t,ch1,lost\n0,40,9,7\n3,80,9,\n");
    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles[0].lost, Some(7));
    assert_eq!(rec.cycles[1].lost, None);
    assert_eq!(rec.edges[2], EdgeRow::after_gap(30, 1, 9));
    assert_eq!(rec.cycles_missing(), 2);
    assert_eq!(rec.gap_report().len(), 2, "{:?}", rec.gap_report());
}

#[test]
fn the_writer_refuses_an_existing_directory_and_writes_nothing_into_it() {
    let tmp = tempfile::tempdir().unwrap();
    let e = RecordingWriter::create(tmp.path(), &meta(), CycleColumns::NONE).unwrap_err();
    assert!(matches!(e, RecordingError::AlreadyExists { .. }), "{e}");
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
}

#[test]
fn discard_removes_what_create_made_so_a_retry_succeeds() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, w) = writer_in(tmp.path(), &meta(), CycleColumns::NONE);
    let truth = TruthWriter::create(&dir).unwrap();
    w.discard().unwrap();
    truth.discard().unwrap();
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    RecordingWriter::create(&dir, &meta(), CycleColumns::NONE).unwrap().finish().unwrap();
}

#[test]
fn the_gap_report_gives_times_in_seconds_and_each_channel_its_own_gaps() {
    // clock 20 MHz: t = 2_000_000 ticks is 0.1 s.
    let edges = "t,ch,count,gap\n1000000,1,1,0\n2000000,1,9,1\n3000000,2,4,1\n";
    let rec = read(CYCLES, edges).unwrap();
    let ch1: Vec<_> = rec.edge_gaps_of(1).map(|g| g.line).collect();
    let ch2: Vec<_> = rec.edge_gaps_of(2).map(|g| g.line).collect();
    assert_eq!((ch1, ch2), (vec![3], vec![4]));
    let report = rec.gap_report();
    assert_eq!(
        report,
        [
            "edges.csv:3: channel 1 lost transitions between t = 0.050000 s (count 1) and \
             t = 0.100000 s (count 9), at least 7",
            "edges.csv:4: channel 2 lost transitions before its first row (t = 0.150000 s)",
        ]
    );
}

#[test]
fn the_duration_runs_from_the_first_to_the_last_freeze() {
    let tmp = tempfile::tempdir().unwrap();
    let cycles = "cycle,t,ch1\n0,1000000,0\n1,11000000,0\n";
    let dir = raw(tmp.path(), Some(META), Some(cycles), Some(EDGES)).unwrap();
    assert_eq!(Recording::read(&dir).unwrap().duration_s(), 0.5);
    let dir = raw(tmp.path(), Some(META), Some("cycle,t,ch1\n0,7,0\n"), Some(EDGES)).unwrap();
    assert_eq!(Recording::read(&dir).unwrap().duration_s(), 0.0);
}
