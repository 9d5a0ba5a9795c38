//! What readers must accept: unknown files, keys and columns; any column order; empty optional
//! cells; defaults; a lenient mode for a truncated final row.

use crate::common;

use common::{assert_at, raw, read, read_with, CYCLES, EDGES, META};
use recording::{Cycle, ReadMode, Recording, RecordingError, SourceKind};

#[test]
fn unknown_files_keys_tables_and_columns_are_ignored() {
    let tmp = tempfile::tempdir().unwrap();
    let meta = format!(
        "operator = \"ann\"\n{}\nshaft_length = 0.3\n[ch1.calibration]\nok = true\n[analog]\nrate = 5\n",
        META.replace("[ch2]", "note = \"x\"\n[ch2]").replace("kind = \"hw-sim\"", "kind = \"hw-sim\"\nseed = 7")
    );
    let cycles = "cycle,t,ch1,temperature\n0,100,0,21.5\n1,200,1,oops\n";
    let edges = "t,ch,count,comment\n50,1,1,first\n60,1,0,\n";
    let dir = raw(tmp.path(), Some(&meta), Some(cycles), Some(edges)).unwrap();
    std::fs::write(dir.join("analog.csv"), "garbage,,,\n").unwrap();
    std::fs::write(dir.join("README"), "notes").unwrap();
    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles[1].ch1, 1);
    assert_eq!(rec.edges.len(), 2);
    assert_eq!(rec.meta.ch1.counts_per_rev, 400);
    assert_eq!(rec.meta.source.kind, SourceKind::HwSim);
    assert_eq!(rec.meta.source.extra.get("seed").and_then(|v| v.as_integer()), Some(7));
    assert!(!rec.meta.source.extra.contains_key("kind"));
}

#[test]
fn columns_may_come_in_any_order() {
    let cycles = "flags,a_est,u,ch2,t,v_est,ch1,x_est,cycle\n3,-1.5,0.25,40,100,2e3,7,6.75,0\n";
    let edges = "count,t,ch\n7,50,1\n40,60,2\n";
    let rec = read(cycles, edges).unwrap();
    let want = Cycle {
        cycle: 0,
        t: 100,
        ch1: 7,
        ch2: Some(40),
        u: Some(0.25),
        x_est: Some(6.75),
        v_est: Some(2000.0),
        a_est: Some(-1.5),
        flags: Some(3),
        lost: None,
    };
    assert_eq!(rec.cycles, [want]);
    assert_eq!(rec.edges[1].ch, 2);
    assert_eq!(rec.edges[1].count, 40);
    assert_eq!(rec.edges[0].t, 50);
}

#[test]
fn empty_optional_cells_and_absent_columns_are_none() {
    let cycles = "cycle,t,ch1,ch2,u,flags\n0,100,0,,,\n1,200,1,5,-0.5,\n";
    let rec = read(cycles, EDGES).unwrap();
    let c = &rec.cycles;
    assert_eq!((c[0].ch2, c[0].u, c[0].flags), (None, None, None));
    assert_eq!((c[1].ch2, c[1].u), (Some(5), Some(-0.5)));
    assert_eq!((c[1].x_est, c[1].v_est, c[1].a_est), (None, None, None));
}

#[test]
fn defaults_and_integers_for_floats() {
    let tmp = tempfile::tempdir().unwrap();
    let meta = "format = \"stampd-recording/1\"\nclock_hz = 20000000\nservo_hz = 1000\n\
                [ch1]\ncounts_per_rev = 400\n[ch2]\ncounts_per_rev = 20000\n";
    let rec =
        Recording::read(&raw(tmp.path(), Some(meta), Some(CYCLES), Some(EDGES)).unwrap()).unwrap();
    assert_eq!(rec.meta.clock_hz, 20e6);
    assert_eq!(rec.meta.ch1.skip, 0);
    assert!(rec.meta.ch2.unwrap().all_edges);
    assert_eq!(rec.meta.source.kind, SourceKind::External);
}

#[test]
fn whitespace_crlf_bom_and_blank_lines_are_tolerated() {
    let cycles = "\u{feff}cycle, t ,ch1\r\n0, 100 ,0\r\n\r\n1,200,-1\r\n";
    let rec = read(cycles, EDGES).unwrap();
    assert_eq!(rec.cycles.len(), 2);
    assert_eq!(rec.cycles[1].ch1, -1);
}

#[test]
fn lenient_read_drops_only_a_truncated_final_row() {
    let tmp = tempfile::tempdir().unwrap();
    let cycles = "cycle,t,ch1\n0,100,0\n1,200,1\n2,3";
    let edges = "t,ch,count\n50,1,1\n60,1,0\n150,1";
    let dir = raw(tmp.path(), Some(META), Some(cycles), Some(edges)).unwrap();
    assert!(matches!(Recording::read(&dir), Err(RecordingError::Truncated { .. })));
    let (rec, dropped) = Recording::read_lenient(&dir).unwrap();
    assert_eq!(rec.cycles.len(), 2);
    assert_eq!(rec.edges.len(), 2);
    assert_eq!(dropped.len(), 2);
    assert!(dropped[0].path.ends_with("cycles.csv"));
    assert_eq!((dropped[0].line, dropped[0].text.as_str()), (4, "2,3"));
    assert!(dropped[1].path.ends_with("edges.csv"));
    assert_eq!(dropped[1].line, 4);
    assert!(dropped[1].to_string().contains("edges.csv:4"));
}

#[test]
fn lenient_read_keeps_every_other_error() {
    let tmp = tempfile::tempdir().unwrap();
    // Complete file: no warning.
    let dir = raw(tmp.path(), Some(META), Some(CYCLES), Some(EDGES)).unwrap();
    assert!(Recording::read_lenient(&dir).unwrap().1.is_empty());
    // A malformed complete row is still an error.
    let e =
        read_with("cycle,t,ch1\n0,x,0\n1,2", EDGES, ReadMode::Lenient).map(|(r, _)| r).unwrap_err();
    assert_at(&e, "cycles.csv", Some(2));
    // A truncated header is not a row: still an error.
    let e = read_with(CYCLES, "t,ch,cou", ReadMode::Lenient).map(|(r, _)| r).unwrap_err();
    assert!(matches!(e, RecordingError::Truncated { .. }), "{e}");
    assert_at(&e, "edges.csv", Some(1));
}

#[test]
fn a_truncated_header_after_blank_lines_is_still_not_a_row() {
    // Blank lines before the header are not a header: the truncated line is the header.
    let e = read_with(CYCLES, "\n\nt,ch,cou", ReadMode::Lenient).map(|(r, _)| r).unwrap_err();
    assert!(matches!(e, RecordingError::Truncated { .. }), "{e}");
    assert_at(&e, "edges.csv", Some(3));
}
