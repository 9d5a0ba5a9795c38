//! Every error the contract asks of a reader names the file, the line and what is wrong.

use crate::common;

use common::{assert_at, raw, CYCLES, EDGES, META};
use recording::{Recording, RecordingError};

/// The error reading a recording made of these texts (a read that succeeds gives `None`).
fn try_read_err(
    meta: Option<&str>,
    cycles: Option<&str>,
    edges: Option<&str>,
) -> std::io::Result<Option<RecordingError>> {
    let tmp = tempfile::tempdir()?;
    let dir = raw(tmp.path(), meta, cycles, edges)?;
    Ok(Recording::read(&dir).err())
}

#[test]
fn the_fixture_itself_reads() {
    let tmp = tempfile::tempdir().unwrap();
    let rec =
        Recording::read(&raw(tmp.path(), Some(META), Some(CYCLES), Some(EDGES)).unwrap()).unwrap();
    assert_eq!(rec.cycles.len(), 2);
    assert_eq!(rec.edges.len(), 3);
}

#[test]
fn missing_files_are_named() {
    for (meta, cycles, edges, file) in [
        (None, Some(CYCLES), Some(EDGES), "meta.toml"),
        (Some(META), None, Some(EDGES), "cycles.csv"),
        (Some(META), Some(CYCLES), None, "edges.csv"),
    ] {
        let e = try_read_err(meta, cycles, edges).unwrap().unwrap();
        assert!(matches!(e, RecordingError::MissingFile { .. }), "{e}");
        assert_at(&e, file, None);
        assert!(e.to_string().contains("missing file"));
    }
}

#[test]
fn missing_required_keys_are_named() {
    for key in ["format", "clock_hz", "servo_hz", "counts_per_rev"] {
        let meta: String = META
            .lines()
            // Dropping ch1's counts_per_rev only: ch2's stays.
            .filter(|l| !(l.starts_with(key) && !l.contains("20000\"") && !l.ends_with("20000")))
            .map(|l| format!("{l}\n"))
            .collect();
        let e = try_read_err(Some(&meta), Some(CYCLES), Some(EDGES)).unwrap().unwrap();
        match &e {
            RecordingError::MissingKey { key: k, .. } => assert!(k.ends_with(key), "{e}"),
            other => panic!("expected MissingKey {key}, got {other}"),
        }
        assert_at(&e, "meta.toml", None);
        assert!(e.to_string().contains(key));
    }
}

#[test]
fn ch2_without_counts_per_rev_is_a_missing_key() {
    let meta = META.replace("counts_per_rev = 20000", "all_edges = true");
    let e = try_read_err(Some(&meta), Some(CYCLES), Some(EDGES)).unwrap().unwrap();
    assert!(matches!(e, RecordingError::MissingKey { key: "ch2.counts_per_rev", .. }), "{e}");
}

#[test]
fn bad_format_string_names_line() {
    let meta = format!("# a comment\n{}", META.replace("recording/1", "recording/2"));
    let e = try_read_err(Some(&meta), Some(CYCLES), Some(EDGES)).unwrap().unwrap();
    assert!(matches!(e, RecordingError::BadFormat { .. }), "{e}");
    assert_at(&e, "meta.toml", Some(2));
    assert!(e.to_string().contains("stampd-recording/2"));
}

#[test]
fn wrong_typed_and_impossible_meta_values_name_line() {
    let cases = [
        ("clock_hz = 20000000.0", "clock_hz = \"fast\"", 2),
        ("servo_hz = 1000.0", "servo_hz = -1.0", 3),
        ("counts_per_rev = 400", "counts_per_rev = 0", 5),
        ("counts_per_rev = 400", "counts_per_rev = -4", 5),
        ("kind = \"hw-sim\"", "kind = \"matlab\"", 9),
        ("[ch2]", "[ch2", 6),
    ];
    for (from, to, line) in cases {
        let e = try_read_err(Some(&META.replace(from, to)), Some(CYCLES), Some(EDGES))
            .unwrap()
            .unwrap();
        assert!(
            matches!(e, RecordingError::MetaSyntax { .. } | RecordingError::BadMetaValue { .. }),
            "{to}: {e}"
        );
        assert_at(&e, "meta.toml", Some(line));
        let key = to.trim_start_matches('[').split(' ').next().unwrap();
        assert!(e.to_string().contains(key), "{e} does not name {key}");
    }
}

#[test]
fn missing_columns_are_named() {
    for column in ["cycle", "t", "ch1"] {
        let header: Vec<_> = ["cycle", "t", "ch1"].into_iter().filter(|c| *c != column).collect();
        let cycles = format!("{}\n0,100\n", header.join(","));
        let e = try_read_err(Some(META), Some(&cycles), Some(EDGES)).unwrap().unwrap();
        assert!(matches!(e, RecordingError::MissingColumn { column: c, .. } if c == column), "{e}");
        assert_at(&e, "cycles.csv", Some(1));
    }
    for column in ["t", "ch", "count"] {
        let header: Vec<_> = ["t", "ch", "count"].into_iter().filter(|c| *c != column).collect();
        let edges = format!("{}\n1,1\n", header.join(","));
        let e = try_read_err(Some(META), Some(CYCLES), Some(&edges)).unwrap().unwrap();
        assert!(matches!(e, RecordingError::MissingColumn { column: c, .. } if c == column), "{e}");
        assert_at(&e, "edges.csv", Some(1));
    }
}

/// The error of [`META`] with `text` as `file` (`cycles.csv` or `edges.csv`), the fixture as the
/// other file.
fn refused(file: &str, text: &str) -> RecordingError {
    let (cycles, edges) = if file == "cycles.csv" { (text, EDGES) } else { (CYCLES, text) };
    try_read_err(Some(META), Some(cycles), Some(edges)).unwrap().expect(text)
}

#[test]
fn a_row_out_of_order_or_of_the_wrong_shape_names_file_line_and_what() {
    // The file, its text, the line of the error, the error's variant and what its message says
    // after `FILE:LINE: `.
    let cases = [
        ("cycles.csv", "", 1, "MissingHeader", "empty file, expected a header row"),
        (
            "cycles.csv",
            "cycle,t,ch1\n0,100,0\n1,200,0\n2,199,0\n",
            4,
            "TimeDecreasing",
            "t = 199 is before the previous row's t = 200",
        ),
        (
            "edges.csv",
            "t,ch,count\n50,1,1\n60,2,5\n55,1,2\n",
            4,
            "TimeDecreasing",
            "t = 55 is before the previous row's t = 60",
        ),
        (
            "cycles.csv",
            "cycle,t,ch1\n0,100,0\n0,200,0\n",
            3,
            "CycleOrder",
            "cycle 0 does not come after cycle 0",
        ),
        // ch1, skip 0: a jump of 2.
        (
            "edges.csv",
            "t,ch,count\n1,1,5\n2,1,6\n3,1,8\n",
            4,
            "CountJump",
            "channel 1 count jumps from 6 to 8, more than 1",
        ),
        // ch2 defaults to all_edges = true; ch1 rows in between do not reset its history.
        (
            "edges.csv",
            "t,ch,count\n1,2,5\n2,1,0\n3,2,3\n",
            4,
            "CountJump",
            "channel 2 count jumps from 5 to 3, more than 1",
        ),
        // A short row in the middle; a row of one cell is a short row, not a blank line.
        (
            "cycles.csv",
            "cycle,t,ch1\n0,100\n1,200,1\n",
            2,
            "FieldCount",
            "row has 2 fields, the header has 3",
        ),
        (
            "cycles.csv",
            "cycle,t,ch1\n0,100,0\n7\n1,200,1\n",
            3,
            "FieldCount",
            "row has 1 fields, the header has 3",
        ),
        (
            "edges.csv",
            "t,ch,count\n1,3,0\n",
            2,
            "UnknownChannel",
            "column `ch`: channel 3 is not described in meta.toml",
        ),
        // A truncated last row, even one that happens to parse.
        (
            "cycles.csv",
            "cycle,t,ch1\n0,100,0\n1,20",
            3,
            "Truncated",
            "truncated row (no end of line): \"1,20\"",
        ),
        (
            "edges.csv",
            "t,ch,count\n50,1,1\n60,1,2",
            3,
            "Truncated",
            "truncated row (no end of line): \"60,1,2\"",
        ),
    ];
    for (file, text, line, variant, what) in cases {
        let e = refused(file, text);
        assert!(format!("{e:?}").starts_with(&format!("{variant} {{")), "{text:?}: {e:?}");
        assert_at(&e, file, Some(line));
        let message = e.to_string();
        assert!(message.contains(&format!("{file}:{line}: {what}")), "{text:?}: {message}");
    }
}

#[test]
fn duplicate_known_column_is_refused() {
    let e =
        try_read_err(Some(META), Some("cycle,t,ch1,t\n0,1,2,3\n"), Some(EDGES)).unwrap().unwrap();
    assert!(matches!(e, RecordingError::DuplicateColumn { .. }), "{e}");
}

#[test]
fn equal_t_is_allowed() {
    let tmp = tempfile::tempdir().unwrap();
    let edges = "t,ch,count\n50,1,1\n50,2,7\n50,1,2\n";
    let rec =
        Recording::read(&raw(tmp.path(), Some(META), Some(CYCLES), Some(edges)).unwrap()).unwrap();
    assert_eq!(rec.edges.len(), 3);
}

#[test]
fn malformed_values_name_line_and_column() {
    let cases = [
        ("cycles.csv", "cycle,t,ch1\n0,100,0\n1,2x0,1\n", 3, "t"),
        ("cycles.csv", "cycle,t,ch1\n0,100,0\n-1,200,1\n", 3, "cycle"),
        ("cycles.csv", "cycle,t,ch1\n0,100,1.5\n", 2, "ch1"),
        ("cycles.csv", "cycle,t,ch1\n0,100,\n", 2, "ch1"),
        ("cycles.csv", "cycle,t,ch1,u\n0,100,1,volts\n", 2, "u"),
        ("cycles.csv", "cycle,t,ch1,flags\n0,100,1,4294967296\n", 2, "flags"),
        ("cycles.csv", "cycle,t,ch1,x_est\n0,100,1,1e\n", 2, "x_est"),
        ("edges.csv", "t,ch,count\n1,1,0\n2,one,1\n", 3, "ch"),
        ("edges.csv", "t,ch,count\n1,1,0\n2,1,1\n3,1,zz\n", 4, "count"),
    ];
    for (file, text, line, column) in cases {
        let e = if file == "cycles.csv" {
            try_read_err(Some(META), Some(text), Some(EDGES)).unwrap().unwrap()
        } else {
            try_read_err(Some(META), Some(CYCLES), Some(text)).unwrap().unwrap()
        };
        assert!(
            matches!(&e, RecordingError::Malformed { column: c, .. } if *c == column),
            "{text:?}: {e}"
        );
        assert_at(&e, file, Some(line));
        assert!(e.to_string().contains(&format!("`{column}`")));
    }
}

#[test]
fn channel_2_without_its_meta_is_refused() {
    // No [ch2] in meta: channel-2 data is refused, in edges and in cycles (channel 3 always:
    // see a_row_out_of_order_or_of_the_wrong_shape_names_file_line_and_what).
    let meta = META.replace("[ch2]\ncounts_per_rev = 20000\n", "");
    let e = try_read_err(Some(&meta), Some(CYCLES), Some("t,ch,count\n1,1,0\n2,2,0\n"))
        .unwrap()
        .unwrap();
    assert!(matches!(e, RecordingError::UnknownChannel { ch: 2, .. }), "{e}");
    assert_at(&e, "edges.csv", Some(3));
    let e = try_read_err(Some(&meta), Some("cycle,t,ch1,ch2\n0,1,0,\n1,2,0,7\n"), Some(EDGES))
        .unwrap()
        .unwrap();
    assert!(matches!(e, RecordingError::UnknownChannel { column: "ch2", .. }), "{e}");
    assert_at(&e, "cycles.csv", Some(3));
}

#[test]
fn a_row_with_an_empty_first_cell_is_not_a_blank_line() {
    // Only a line with nothing on it is skipped; an empty `cycle` or `t` is an error.
    for (file, text, column) in [
        ("cycles.csv", "cycle,t,ch1\n0,100,0\n,200,1\n", "cycle"),
        ("edges.csv", "t,ch,count\n50,1,1\n,1,0\n", "t"),
    ] {
        let e = if file == "cycles.csv" {
            try_read_err(Some(META), Some(text), Some(EDGES))
        } else {
            try_read_err(Some(META), Some(CYCLES), Some(text))
        }
        .unwrap()
        .unwrap();
        assert!(
            matches!(&e, RecordingError::Malformed { column: c, .. } if *c == column),
            "{text:?}: {e}"
        );
        assert_at(&e, file, Some(3));
    }
    // A row of one cell is a short row, not a blank line: in
    // a_row_out_of_order_or_of_the_wrong_shape_names_file_line_and_what.
}
