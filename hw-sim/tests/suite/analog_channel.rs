//! The analog sin/cos channel: noise statistics, saturation, the comparators that drive
//! channel 1's counter, the recorded files and determinism.

use hw_sim::{
    Analog, EncoderConfig, EncodersConfig, Mount, Plant, PlantConfig, ProfileConfig, Scenario,
    World,
};

fn world_at_rest(analog: Analog, offset_counts: f64) -> World {
    let motion = PlantConfig::profile(ProfileConfig::default());
    let mut ch1 = EncoderConfig::ideal(1000, Mount::Motor);
    ch1.offset = offset_counts;
    ch1.analog = Some(analog);
    World::new(&motion, &EncodersConfig { ch1, ch2: None }, 7).unwrap()
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0))
}

#[test]
fn noise_has_the_configured_variance_on_each_track_and_the_signal_as_mean() {
    let analog = Analog::default();
    // 1.3 counts: line phase 0.45, both signals well inside the ADC range.
    let mut world = world_at_rest(analog.clone(), 1.3);
    let n = 40_000;
    let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let s = world.sample_adc().unwrap();
        a.push(f64::from(s[0]));
        b.push(f64::from(s[1]));
    }
    let tau = world.analog_line_truth().unwrap();
    assert!((tau - 0.45).abs() < 1e-12, "{tau}");
    let ideal = analog.signals(tau);
    for (track, (v, want)) in [(&a, 1.68), (&b, 3.04)].into_iter().enumerate() {
        let (m, var) = mean_var(v);
        // Rounding to whole codes adds 1/12 to the variance (Sheppard).
        let expected = want + 1.0 / 12.0;
        assert!(
            (var / expected - 1.0).abs() < 0.04,
            "track {track}: variance {var}, expected {expected}"
        );
        assert!((m - (2048.0 + ideal[track])).abs() < 0.05, "track {track}: mean {m}");
    }
}

#[test]
fn noise_free_signals_sample_exactly() {
    let analog = Analog { noise_variance: [0.0, 0.0], ..Analog::default() };
    // Line phase 0.125: a = b = 1800 / sqrt 2.
    let mut world = world_at_rest(analog, 0.0);
    let s = world.sample_adc().unwrap();
    let v = (2048.0 + 1800.0 * std::f64::consts::FRAC_1_SQRT_2).round() as u16;
    assert_eq!(s, [v, v]);
}

#[test]
fn the_adcs_saturate_at_both_ends_of_their_range() {
    let analog = Analog { amplitude: 3000.0, ..Analog::default() };
    for (offset, want) in [(0.5, 4095), (2.5, 0)] {
        // 0.5 counts: line phase 0.25, a at its peak; 2.5 counts: 0.75, a at its trough.
        let mut world = world_at_rest(analog.clone(), offset);
        let s = world.sample_adc().unwrap();
        assert_eq!(s[0], want, "offset {offset}");
    }
    let mut world = world_at_rest(analog, 0.5);
    for _ in 0..1000 {
        assert_eq!(world.sample_adc().unwrap()[0], 4095);
    }
}

#[test]
fn a_world_without_an_analog_channel_drives_no_adc() {
    let motion = PlantConfig::profile(ProfileConfig::default());
    let enc = EncodersConfig { ch1: EncoderConfig::ideal(100, Mount::Motor), ch2: None };
    let mut world = World::new(&motion, &enc, 0).unwrap();
    assert_eq!(world.sample_adc(), None);
    assert_eq!(world.analog_line_truth(), None);
}

const SWEEP: &str = r#"
servo_hz = 1000.0
duration = 0.5
seed = 3
[plant]
kind = "profile"
[plant.profile]
velocity = 0.37
[encoders.ch1]
lines = 1000
mount = "motor"
[encoders.ch1.analog]
offset = [0.05, -0.04]
amplitude_mismatch = 0.1
phase_error_deg = 8.0
harmonics = [0.01, 0.05]
"#;

fn read_csv(path: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(|l| l.split(',').map(str::to_string).collect()).collect()
}

/// The quadrant of the noise-free signals: 0 with `a > 0, b > 0`, then on in `τ`'s order.
fn quadrant(s: [f64; 2]) -> i64 {
    match (s[0] >= 0.0, s[1] >= 0.0) {
        (true, true) => 0,
        (true, false) => 1,
        (false, false) => 2,
        (false, true) => 3,
    }
}

fn counter_follows_the_comparators(first_quadrant_count: u8) {
    let set = [format!("encoders.ch1.analog.first_quadrant_count={first_quadrant_count}")];
    let scenario = Scenario::parse(SWEEP, "sweep", &set).unwrap();
    let analog = scenario.encoders.ch1.analog.clone().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("rec");
    hw_sim::record(&scenario, &rec, &mut |_, _| {}).unwrap();
    let cycles = read_csv(&rec.join("cycles.csv"));
    let truth = read_csv(&tmp.path().join("rec.truth-analog.csv"));
    let samples = read_csv(&rec.join("analog.csv"));
    assert_eq!(cycles.len(), 500);
    assert_eq!(truth.len(), 500);
    assert_eq!(samples.len(), 500);
    let mut checked = 0;
    for (c, t) in cycles.iter().zip(&truth) {
        assert_eq!(c[0], t[0]);
        let count: i64 = c[2].parse().unwrap();
        let line: f64 = t[2].parse().unwrap();
        let s = analog.signals(line);
        // Skip samples within a hair of a switching point.
        if s.iter().all(|v| v.abs() > 1e-6) {
            let want = (quadrant(s) + i64::from(first_quadrant_count)).rem_euclid(4);
            assert_eq!(count.rem_euclid(4), want, "cycle {}", c[0]);
            checked += 1;
        }
    }
    assert!(checked > 490);
    // The line phase advances with the counter: 0.37 rad/s on 1000 lines is ~29 lines in 0.5 s.
    let last: f64 = truth[499][2].parse().unwrap();
    let start = 0.125 - f64::from(first_quadrant_count) / 4.0;
    assert!((last - start - 0.37 * 0.499 * 1000.0 / std::f64::consts::TAU).abs() < 1e-6);
}

#[test]
fn the_counter_follows_the_thresholded_signals() {
    counter_follows_the_comparators(0);
}

#[test]
fn a_misaligned_counter_is_off_by_the_configured_quarter_lines() {
    counter_follows_the_comparators(3);
}

#[test]
fn recordings_with_an_analog_channel_are_deterministic() {
    let scenario = Scenario::parse(SWEEP, "sweep", &[]).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for name in ["a", "b"] {
        let rec = tmp.path().join(name);
        hw_sim::record(&scenario, &rec, &mut |_, _| {}).unwrap();
        files.push((
            std::fs::read(rec.join("analog.csv")).unwrap(),
            std::fs::read(tmp.path().join(format!("{name}.truth-analog.csv"))).unwrap(),
        ));
    }
    assert_eq!(files[0], files[1]);
    let other = Scenario::parse(SWEEP, "sweep", &["seed=4".to_string()]).unwrap();
    let rec = tmp.path().join("c");
    hw_sim::record(&other, &rec, &mut |_, _| {}).unwrap();
    assert_ne!(std::fs::read(rec.join("analog.csv")).unwrap(), files[0].0);
}

#[test]
fn the_seed_scenario_loads_and_sweeps_lines_both_ways() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/analog-seed.toml");
    let scenario = Scenario::load(&path, &[]).unwrap();
    assert_eq!(scenario.cycles(), 2849);
    assert_eq!(scenario.encoders.ch1.lines, 1000);
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("seed");
    hw_sim::record(&scenario, &rec, &mut |_, _| {}).unwrap();
    let truth = read_csv(&tmp.path().join("seed.truth-analog.csv"));
    let lines: Vec<f64> = truth.iter().map(|r| r[2].parse().unwrap()).collect();
    let (lo, hi) =
        lines.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(hi - lo > 30.0, "swept {lo}..{hi}");
    let reversals = lines.windows(3).filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0).count();
    assert!(reversals >= 2, "{reversals}");
    // Every sample lies inside the ADC range: the scenario's signals do not saturate.
    for r in read_csv(&rec.join("analog.csv")) {
        for v in &r[2..4] {
            let v: u16 = v.parse().unwrap();
            assert!(v > 0 && v < 4095);
        }
    }
}

#[test]
fn bad_analog_settings_are_refused_naming_the_key() {
    let cases = [
        ("encoders.ch1.analog.amplitude=-1.0", "encoders.ch1.analog.amplitude"),
        ("encoders.ch1.analog.first_quadrant_count=4", "first_quadrant_count"),
        ("encoders.ch1.analog.noise_variance=[1.0, -2.0]", "noise_variance"),
        ("encoders.ch1.analog.offset=[1.5, 0.0]", "encoders.ch1.analog"),
        ("encoders.ch2={ lines = 10, mount = \"motor\", analog = {} }", "encoders.ch2.analog"),
    ];
    for (set, key) in cases {
        let err = Scenario::parse(SWEEP, "sweep", &[set.to_string()]).unwrap_err();
        assert!(err.to_string().contains(key), "{set}: {err}");
    }
}
