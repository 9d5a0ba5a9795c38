//! The `[command]` reaches the DAC at each freeze and is recorded in `u`, after the DAC's
//! 16-bit quantisation; it drives a dynamics plant.

use crate::record_support;

use record_support::record;

fn quantised(volts: f64) -> f64 {
    (volts / 10.0 * 32768.0).round().clamp(-32768.0, 32767.0) * 10.0 / 32768.0
}

#[test]
fn u_is_the_quantised_command_at_each_freeze() {
    let r = record("triangle-command-motor", &[]);
    assert_eq!(r.rec.cycles.len(), 200);
    for c in &r.rec.cycles {
        let t = c.cycle as f64 / 1000.0;
        let p = (10.0 * t + 0.25).rem_euclid(1.0);
        let tri = 2.0 * (1.0 - 4.0 * (p - 0.5).abs());
        assert!((c.u.unwrap() - quantised(tri)).abs() < 1e-9, "cycle {}", c.cycle);
    }
    assert!(r.rec.meta.ch2.is_none());
}

#[test]
fn the_command_drives_the_motor() {
    // Constant 1 V: a = 0.05 N·m / 1e-4 kg·m² = 500 rad/s², x = a t² / 2 (the command is
    // applied from the freeze at t = 0).
    let r = record("triangle-command-motor", &["command={ kind = \"constant\", volts = 1.0 }"]);
    let volts = quantised(1.0);
    for (c, t) in r.rec.cycles.iter().zip(&r.truth.cycles) {
        let tt = c.cycle as f64 / 1000.0;
        let x = 0.5 * 500.0 * volts * tt * tt * 400.0 / std::f64::consts::TAU;
        assert!((t.x_true - x).abs() < 1e-6 * x.max(1.0), "cycle {}", c.cycle);
        assert_eq!(c.ch1, (x + 0.5).floor() as i64);
    }
    let r = record("triangle-command-motor", &["command={ kind = \"constant\", volts = 0.0 }"]);
    assert!(r.rec.cycles.iter().all(|c| c.ch1 == 0) && r.rec.edges.is_empty());
}

#[test]
fn overrides_act_together_and_leftover_keys_are_named() {
    let sets = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    // Changing the kind keeps the triangle's other keys: named in the error.
    let err = hw_sim::Scenario::load(
        &testkit::scenario("tests/triangle-command-motor"),
        &sets(&["command.kind=constant", "command.volts=1.0"]),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("--set command.kind=constant") && err.contains("amplitude"), "{err}");
    // Two overrides that are only valid together.
    let s = hw_sim::Scenario::load(
        &testkit::scenario("tests/triangle-command-motor"),
        &sets(&["command.kind=sine", "command.phase=1.0"]),
    )
    .unwrap();
    assert!(matches!(s.command, Some(hw_sim::Command::Sine { phase, .. }) if phase == 1.0));
}
