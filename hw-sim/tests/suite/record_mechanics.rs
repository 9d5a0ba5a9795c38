//! Shaft mechanics seen in a recording: torsion gives an offset between the encoders
//! proportional to the acceleration; play gives a gap when the torque reverses.

use crate::record_support;

use std::f64::consts::TAU;

use record_support::{ch1_minus_ch2, mean, record};

fn twist_counts(volts: f64) -> f64 {
    let r = record("torsion-constant-command", &[&format!("command.volts={volts}")]);
    // After the torsion mode (18 Hz, ζ = 0.5) has died out.
    mean(ch1_minus_ch2(&r.rec).iter().filter(|c| c.t > 0.15).map(|c| c.diff))
}

#[test]
fn torsion_offset_is_proportional_to_the_acceleration() {
    for volts in [0.1, 0.2] {
        // a = K_T · gain · u / (J_m + J_l); twist = J_l · a / k, in channel-1 counts.
        let a = 0.05 * 2.0 * volts / 5e-5;
        let expected = 4e-5 * a / 0.1 * 400.0 / TAU;
        let seen = twist_counts(volts);
        assert!((seen - expected).abs() < 0.02 * expected, "{volts} V: {seen} vs {expected}");
    }
}

/// Mean offset (ch1 − ch2, ch1 counts) while the command pushes forward and backward,
/// away from the switching instants.
fn offsets(sets: &[&str]) -> (f64, f64) {
    let r = record("backlash-reversing-command", sets);
    let c = ch1_minus_ch2(&r.rec);
    let settled = |x: &&record_support::Compared| (x.t * 4.0).fract() > 0.25;
    let forward = |x: &&record_support::Compared| (x.t * 2.0).fract() < 0.5;
    let fwd = mean(c.iter().filter(settled).filter(forward).map(|x| x.diff));
    let back = mean(c.iter().filter(settled).filter(|x| !forward(x)).map(|x| x.diff));
    (fwd, back)
}

#[test]
fn backlash_shows_its_gap_when_the_torque_reverses() {
    let gap = 0.05 * 400.0 / TAU;
    let (fwd, back) = offsets(&[]);
    assert!((fwd - back - gap).abs() < 0.05 * gap, "{fwd} - {back} vs {gap}");
    // Symmetric about zero: the play is centred.
    assert!((fwd + back).abs() < 0.05 * gap);
    let (fwd, back) = offsets(&["plant.shaft.backlash=0.0"]);
    assert!((fwd - back).abs() < 0.05, "no play: {fwd} - {back}");
}
