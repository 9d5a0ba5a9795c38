//! The analog files: `REC/analog.csv` and `REC.truth-analog.csv` round-trip through the one
//! writer and reader, and bad files get errors naming file, line and problem.

use std::path::{Path, PathBuf};

use recording::{
    read_analog, read_analog_truth, truth_analog_path, AnalogSample, AnalogTruthSample,
    AnalogTruthWriter, AnalogWriter, RecordingError,
};

fn samples() -> Vec<AnalogSample> {
    (0..300u64)
        .filter(|c| c % 7 != 3) // gaps in `cycle` are allowed
        .map(|c| AnalogSample {
            cycle: c,
            t: 20_000 * c + (c % 2),
            adc_a: (c * 13 % 4096) as u16,
            adc_b: if c == 5 { u16::MAX } else { (c * 29 % 4096) as u16 },
        })
        .collect()
}

fn rec_dir(tmp: &Path) -> PathBuf {
    let dir = tmp.join("rec");
    std::fs::create_dir(&dir).unwrap();
    dir
}

#[test]
fn analog_samples_round_trip_and_the_bytes_are_the_documented_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = rec_dir(tmp.path());
    let mut w = AnalogWriter::create(&dir).unwrap();
    for s in &samples() {
        w.write(s).unwrap();
    }
    w.finish().unwrap();
    assert_eq!(read_analog(&dir).unwrap(), Some(samples()));
    let text = std::fs::read_to_string(dir.join("analog.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("cycle,t,adc_a,adc_b"));
    assert_eq!(lines.next(), Some("0,0,0,0"));
    assert_eq!(lines.next(), Some("1,20001,13,29"));
    assert!(text.contains("\n5,100001,65,65535\n"));
    assert!(text.ends_with('\n'));
}

#[test]
fn analog_truth_round_trips_beside_the_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec"); // the writer does not need the directory
    let rows: Vec<_> = (0..200u64)
        .map(|c| AnalogTruthSample::new(c, 20_000 * c, -3.0 + 0.1 * c as f64 + 1e-9))
        .collect();
    let mut w = AnalogTruthWriter::create(&dir).unwrap();
    for r in &rows {
        w.write(r).unwrap();
    }
    w.flush().unwrap();
    w.finish().unwrap();
    assert_eq!(truth_analog_path(&dir), tmp.path().join("rec.truth-analog.csv"));
    assert!(tmp.path().join("rec.truth-analog.csv").exists());
    let back = read_analog_truth(&dir).unwrap().unwrap();
    assert_eq!(back, rows);
    assert!(back.iter().all(|r| (0.0..1.0).contains(&r.tau_true)));
    assert_eq!(back[1].tau_true, rows[1].line_true - (-3.0f64));
}

#[test]
fn absent_files_are_none() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = rec_dir(tmp.path());
    assert_eq!(read_analog(&dir).unwrap(), None);
    assert_eq!(read_analog_truth(&dir).unwrap(), None);
}

#[test]
fn writers_refuse_to_overwrite_and_refuse_rows_out_of_order() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = rec_dir(tmp.path());
    let mut w = AnalogWriter::create(&dir).unwrap();
    assert!(matches!(AnalogWriter::create(&dir), Err(RecordingError::AlreadyExists { .. })));
    let s = AnalogSample { cycle: 4, t: 100, adc_a: 1, adc_b: 2 };
    w.write(&s).unwrap();
    let e = w.write(&AnalogSample { cycle: 4, ..s }).unwrap_err();
    assert!(matches!(e, RecordingError::CycleOrder { line: 3, .. }), "{e}");
    let e = w.write(&AnalogSample { cycle: 5, t: 99, ..s }).unwrap_err();
    assert!(matches!(e, RecordingError::TimeDecreasing { line: 3, .. }), "{e}");
    w.finish().unwrap();
    // Refused rows wrote nothing.
    assert_eq!(read_analog(&dir).unwrap(), Some(vec![s]));

    let mut t = AnalogTruthWriter::create(&dir).unwrap();
    t.write(&AnalogTruthSample::new(2, 50, 0.5)).unwrap();
    let e = t.write(&AnalogTruthSample::new(1, 60, 0.5)).unwrap_err();
    assert!(matches!(e, RecordingError::CycleOrder { .. }), "{e}");
    assert!(matches!(AnalogTruthWriter::create(&dir), Err(RecordingError::AlreadyExists { .. })));
}

/// The error reading `analog.csv` with `text`, as displayed.
fn analog_error(text: &str) -> (RecordingError, String) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = rec_dir(tmp.path());
    std::fs::write(dir.join("analog.csv"), text).unwrap();
    let e = read_analog(&dir).unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("analog.csv"), "{shown}");
    (e, shown)
}

#[test]
fn a_missing_column_is_named() {
    let (e, shown) = analog_error("cycle,t,adc_a\n0,0,1\n");
    assert!(matches!(e, RecordingError::MissingColumn { column: "adc_b", .. }));
    assert!(shown.contains("analog.csv:1:") && shown.contains("adc_b"), "{shown}");
}

#[test]
fn malformed_values_are_named_with_line_and_column() {
    let (e, shown) = analog_error("cycle,t,adc_a,adc_b\n0,0,1,2\n1,10,12x,2\n");
    assert!(matches!(e, RecordingError::Malformed { line: 3, column: "adc_a", .. }));
    assert!(shown.contains("analog.csv:3:") && shown.contains("12x"), "{shown}");
    // Codes are 16-bit: 65536 does not fit.
    let (e, _) = analog_error("cycle,t,adc_a,adc_b\n0,0,1,65536\n");
    assert!(matches!(e, RecordingError::Malformed { line: 2, column: "adc_b", .. }), "{e}");
    let (e, _) = analog_error("cycle,t,adc_a,adc_b\n0,-5,1,2\n");
    assert!(matches!(e, RecordingError::Malformed { line: 2, column: "t", .. }), "{e}");
    let (e, _) = analog_error("cycle,t,adc_a,adc_b\n0,0,1\n");
    assert!(matches!(e, RecordingError::FieldCount { line: 2, .. }), "{e}");
}

#[test]
fn decreasing_time_and_repeated_cycles_are_errors_at_their_line() {
    let (e, shown) = analog_error("cycle,t,adc_a,adc_b\n0,100,1,2\n1,200,1,2\n2,150,1,2\n");
    assert!(matches!(e, RecordingError::TimeDecreasing { line: 4, previous: 200, t: 150, .. }));
    assert!(shown.contains("analog.csv:4:"), "{shown}");
    let (e, _) = analog_error("cycle,t,adc_a,adc_b\n3,100,1,2\n3,200,1,2\n");
    assert!(matches!(e, RecordingError::CycleOrder { line: 3, .. }), "{e}");
}

#[test]
fn a_truncated_final_row_is_an_error() {
    let (e, shown) = analog_error("cycle,t,adc_a,adc_b\n0,100,1,2\n1,200,1");
    assert!(matches!(e, RecordingError::Truncated { line: 3, .. }), "{e}");
    assert!(shown.contains("analog.csv:3:") && shown.contains("truncated"), "{shown}");
}

#[test]
fn a_bad_truth_file_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    let path = truth_analog_path(&dir);
    std::fs::write(&path, "cycle,t,tau_true\n0,0,0.5\n").unwrap();
    let e = read_analog_truth(&dir).unwrap_err();
    assert!(matches!(e, RecordingError::MissingColumn { column: "line_true", .. }), "{e}");
    std::fs::write(&path, "cycle,t,line_true,tau_true\n0,0,0.5,0.5\n1,5,abc,0.1\n").unwrap();
    let e = read_analog_truth(&dir).unwrap_err();
    assert!(e.to_string().contains("truth-analog.csv:3:"), "{e}");
    assert!(matches!(e, RecordingError::Malformed { column: "line_true", .. }), "{e}");
    std::fs::write(&path, "cycle,t,line_true,tau_true\n0,9,0.5,0.5\n1,5,0.6,0.6\n").unwrap();
    let e = read_analog_truth(&dir).unwrap_err();
    assert!(matches!(e, RecordingError::TimeDecreasing { line: 3, .. }), "{e}");
    std::fs::write(&path, "cycle,t,line_true,tau_true\n0,9,0.5,0.5\n1,10,0.6").unwrap();
    let e = read_analog_truth(&dir).unwrap_err();
    assert!(matches!(e, RecordingError::Truncated { line: 3, .. }), "{e}");
}

#[test]
fn flush_hands_the_rows_to_the_os_before_finish() {
    // A reader (stamp-lab on a live run) sees every row written before the flush, while
    // the writer is still open.
    let tmp = tempfile::tempdir().unwrap();
    let dir = rec_dir(tmp.path());
    let mut w = AnalogWriter::create(&dir).unwrap();
    let rows = samples();
    for s in &rows[..10] {
        w.write(s).unwrap();
    }
    w.flush().unwrap();
    assert_eq!(read_analog(&dir).unwrap().as_deref(), Some(&rows[..10]));
    w.finish().unwrap();

    let truth: Vec<_> =
        (0..10u64).map(|c| AnalogTruthSample::new(c, 20_000 * c, 0.25 * c as f64)).collect();
    let mut w = AnalogTruthWriter::create(&dir).unwrap();
    for r in &truth {
        w.write(r).unwrap();
    }
    w.flush().unwrap();
    assert_eq!(read_analog_truth(&dir).unwrap(), Some(truth));
    w.finish().unwrap();
}

#[test]
fn the_truth_writer_creates_the_missing_parent_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("runs").join("day1").join("rec");
    let mut w = AnalogTruthWriter::create(&dir).unwrap();
    let row = AnalogTruthSample::new(0, 0, 1.5);
    w.write(&row).unwrap();
    w.finish().unwrap();
    assert_eq!(truth_analog_path(&dir), tmp.path().join("runs/day1/rec.truth-analog.csv"));
    assert_eq!(read_analog_truth(&dir).unwrap(), Some(vec![row]));
}
