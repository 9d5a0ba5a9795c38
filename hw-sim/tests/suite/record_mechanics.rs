//! Shaft mechanics seen in a recording: torsion gives an offset between the encoders
//! proportional to the acceleration; play gives a gap when the torque reverses.

use crate::record_support;

use std::f64::consts::TAU;

use record_support::{ch1_minus_ch2, mean, record};

/// Motor (ch1) and load (ch2) inertias on a soft, damped shaft; constant command.
const TORSION: &str = r#"
servo_hz = 1000.0
duration = 0.5
[command]
kind = "constant"
volts = 0.1
[plant]
kind = "dynamics"
[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
[plant.load]
inertia = 4e-5
[plant.shaft]
stiffness = 0.1
damping = 9e-4
[encoders.ch1]
lines = 100
mount = "motor"
[encoders.ch2]
lines = 1000
mount = "load"
"#;

fn twist_counts(volts: f64) -> f64 {
    let r = record(TORSION, &[&format!("command.volts={volts}")]);
    // After the torsion mode (18 Hz, ζ = 0.5) has died out.
    mean(
        ch1_minus_ch2(&r.rec)
            .iter()
            .filter(|c| c.t > 0.15)
            .map(|c| c.diff),
    )
}

#[test]
fn torsion_offset_is_proportional_to_the_acceleration() {
    for volts in [0.1, 0.2] {
        // a = K_T · gain · u / (J_m + J_l); twist = J_l · a / k, in channel-1 counts.
        let a = 0.05 * 2.0 * volts / 5e-5;
        let expected = 4e-5 * a / 0.1 * 400.0 / TAU;
        let seen = twist_counts(volts);
        assert!(
            (seen - expected).abs() < 0.02 * expected,
            "{volts} V: {seen} vs {expected}"
        );
    }
}

const BACKLASH: &str = r#"
servo_hz = 1000.0
duration = 1.0
[command]
kind = "square"
amplitude = 0.05
frequency = 2.0
[plant]
kind = "dynamics"
[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
[plant.load]
inertia = 1e-5
[plant.shaft]
stiffness = 10.0
damping = 7e-3
backlash = 0.05
[encoders.ch1]
lines = 100
mount = "motor"
[encoders.ch2]
lines = 1000
mount = "load"
"#;

/// Mean offset (ch1 − ch2, ch1 counts) while the command pushes forward and backward,
/// away from the switching instants.
fn offsets(sets: &[&str]) -> (f64, f64) {
    let r = record(BACKLASH, sets);
    let c = ch1_minus_ch2(&r.rec);
    let settled = |x: &&record_support::Compared| (x.t * 4.0).fract() > 0.25;
    let forward = |x: &&record_support::Compared| (x.t * 2.0).fract() < 0.5;
    let fwd = mean(c.iter().filter(settled).filter(forward).map(|x| x.diff));
    let back = mean(
        c.iter()
            .filter(settled)
            .filter(|x| !forward(x))
            .map(|x| x.diff),
    );
    (fwd, back)
}

#[test]
fn backlash_shows_its_gap_when_the_torque_reverses() {
    let gap = 0.05 * 400.0 / TAU;
    let (fwd, back) = offsets(&[]);
    assert!(
        (fwd - back - gap).abs() < 0.05 * gap,
        "{fwd} - {back} vs {gap}"
    );
    // Symmetric about zero: the play is centred.
    assert!((fwd + back).abs() < 0.05 * gap);
    let (fwd, back) = offsets(&["plant.shaft.backlash=0.0"]);
    assert!((fwd - back).abs() < 0.05, "no play: {fwd} - {back}");
}
