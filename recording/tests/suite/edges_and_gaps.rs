//! Edge positions by the cell convention, jumps allowed by `skip` and `all_edges`, and gaps.

use crate::common;

use common::{assert_at, raw, CYCLES, EDGES, META};
use recording::{position, CycleGap, Recording, RecordingError};

fn read(meta: &str, cycles: &str, edges: &str) -> Result<Recording, RecordingError> {
    let tmp = tempfile::tempdir().map_err(|e| RecordingError::Io {
        path: "tempdir".into(),
        action: "create",
        source: e,
    })?;
    let dir = raw(tmp.path(), Some(meta), Some(cycles), Some(edges))
        .map_err(|e| RecordingError::Io { path: tmp.path().into(), action: "write", source: e })?;
    Recording::read(&dir)
}

fn positions(rec: &Recording, ch: u8) -> Vec<Option<f64>> {
    rec.edge_positions(ch).iter().map(|p| p.position).collect()
}

#[test]
fn positions_in_both_directions_and_at_a_reversal() {
    let rec = read(META, CYCLES, "t,ch,count\n1,1,5\n2,1,6\n3,1,7\n4,1,6\n5,1,5\n").unwrap();
    assert_eq!(positions(&rec, 1), [None, Some(5.5), Some(6.5), Some(6.5), Some(5.5)]);
    let p = rec.edge_positions(1);
    assert_eq!((p[3].t, p[3].count), (4, 6));
}

#[test]
fn positions_follow_each_channel_separately() {
    let edges = "t,ch,count\n1,1,5\n2,2,-100\n3,1,6\n4,2,-101\n5,2,-102\n6,1,5\n";
    let rec = read(META, CYCLES, edges).unwrap();
    assert_eq!(positions(&rec, 1), [None, Some(5.5), Some(5.5)]);
    assert_eq!(positions(&rec, 2), [None, Some(-100.5), Some(-101.5)]);
    assert_eq!(rec.edges_of(2).map(|e| e.t).collect::<Vec<_>>(), [2, 4, 5]);
    assert_eq!(rec.edges_of(1).count(), 3);
}

#[test]
fn skip_allows_jumps_up_to_skip_plus_one() {
    let meta = META.replace("counts_per_rev = 400", "counts_per_rev = 400\nskip = 2");
    // Jumps of 3 and -3 and 0 are fine with skip = 2.
    let rec = read(&meta, CYCLES, "t,ch,count\n1,1,0\n2,1,3\n3,1,0\n4,1,0\n").unwrap();
    assert_eq!(positions(&rec, 1), [None, Some(2.5), Some(0.5), None]);
    // A jump of 4 is not.
    let e = read(&meta, CYCLES, "t,ch,count\n1,1,0\n2,1,3\n3,1,7\n").unwrap_err();
    assert!(matches!(e, RecordingError::CountJump { max: 3, previous: 3, count: 7, .. }), "{e}");
    assert_at(&e, "edges.csv", Some(4));
}

#[test]
fn a_channel_without_all_edges_may_jump() {
    let meta = META.replace("counts_per_rev = 20000", "counts_per_rev = 20000\nall_edges = false");
    let rec = read(&meta, CYCLES, "t,ch,count\n1,2,0\n2,2,40\n3,2,-7\n").unwrap();
    assert_eq!(positions(&rec, 2), [None, Some(39.5), Some(-6.5)]);
    // ... but channel 1 still may not.
    assert!(read(&meta, CYCLES, "t,ch,count\n1,1,0\n2,1,2\n").is_err());
}

#[test]
fn position_of_a_single_transition() {
    assert_eq!(position(-1, 0), Some(-0.5));
    assert_eq!(position(1, 0), Some(0.5));
    assert_eq!(position(3, 3), None);
}

#[test]
fn gaps_are_reported_not_refused() {
    let cycles = "cycle,t,ch1\n0,10,0\n1,20,0\n4,50,0\n5,60,0\n7,80,0\n";
    let rec = read(META, cycles, EDGES).unwrap();
    assert_eq!(
        rec.gaps,
        [
            CycleGap { first_missing: 2, missing: 2, line: 4 },
            CycleGap { first_missing: 6, missing: 1, line: 6 },
        ]
    );
    assert_eq!(rec.cycles.len(), 5);
}

#[test]
fn a_late_first_cycle_is_a_gap_from_zero() {
    let rec = read(META, "cycle,t,ch1\n3,10,0\n4,20,0\n", EDGES).unwrap();
    assert_eq!(rec.gaps, [CycleGap { first_missing: 0, missing: 3, line: 2 }]);
}

#[test]
fn consecutive_cycles_have_no_gaps() {
    assert!(read(META, CYCLES, EDGES).unwrap().gaps.is_empty());
}
