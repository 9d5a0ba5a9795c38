//! Edge exactness of the world against analytic crossing times: every transition, at the
//! right time, with the right count, at reversals and at very high speed.

use std::f64::consts::{PI, TAU};

use hw_sim::{
    Edge, EncoderConfig, EncodersConfig, Jitter, Mount, Plant, PlantConfig, ProfileConfig,
    SineTerm, World,
};

fn run(world: &mut World, t_end: f64, servo_hz: f64) -> Vec<Edge> {
    let mut edges = Vec::new();
    let n = (t_end * servo_hz).round() as u64;
    for k in 1..=n {
        world.advance(k as f64 / servo_hz, 0.0, &mut |e| edges.push(e));
    }
    edges
}

fn ch1_only(lines: u32) -> EncodersConfig {
    EncodersConfig { ch1: EncoderConfig::ideal(lines, Mount::Motor), ch2: None }
}

fn sine(amplitude_rad: f64, frequency: f64) -> SineTerm {
    SineTerm { amplitude: Some(amplitude_rad), velocity_amplitude: None, frequency, phase: 0.0 }
}

/// Expected (time, count after) of x(t) = A sin(ωt) counts crossing every c - 0.5.
fn sine_crossings(a: f64, omega: f64, t_end: f64) -> Vec<(f64, i64)> {
    let mut out = Vec::new();
    let top = a.floor() as i64 + 1;
    let periods = (t_end * omega / TAU).ceil() as i64;
    for c in -top..=top {
        let level = c as f64 - 0.5;
        if level.abs() >= a {
            continue;
        }
        let s = (level / a).asin();
        for n in 0..=periods {
            let base = TAU * n as f64;
            // Rising through the level (count c), then falling through it (count c - 1).
            for (phase, count) in [(s, c), (PI - s, c - 1)] {
                let mut ph = phase + base;
                if ph < 0.0 {
                    ph += TAU * (periods + 1) as f64;
                }
                let t = ph / omega;
                if t > 0.0 && t <= t_end {
                    out.push((t, count));
                }
            }
        }
    }
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out
}

#[test]
fn reversals_inside_steps_are_exact() {
    // 1 kHz swing of ±10.5000001 counts: the turning points sit a hair past a level, so
    // two transitions fall inside one 10 µs step, around each reversal.
    let a_counts = 10.500_000_1;
    let k = 400.0 / TAU;
    let f = 1000.0;
    let cfg = PlantConfig::profile(ProfileConfig {
        sine: vec![sine(a_counts / k, f)],
        ..ProfileConfig::default()
    });
    let mut world = World::new(&cfg, &ch1_only(100), 0).unwrap();
    let t_end = 0.01;
    let edges = run(&mut world, t_end, 10_000.0);
    let expected = sine_crossings(a_counts, TAU * f, t_end);
    assert_eq!(edges.len(), expected.len(), "number of transitions");
    assert_eq!(edges.len(), 10 * 2 * 22, "22 levels (-10.5 ..= 10.5) crossed twice a period");
    for (e, (t, c)) in edges.iter().zip(&expected) {
        assert_eq!(e.count, *c, "count after the transition at {t}");
        assert!((e.time_s - t).abs() < 1e-10, "{} vs {t}", e.time_s);
    }
    assert_eq!(world.counts()[0], 0);
}

#[test]
fn very_high_speed_loses_no_transition() {
    // 10^7 counts/s (the MicroGiant's limit): 100 transitions in every 10 µs step.
    let v_counts = 1e7;
    let cfg = PlantConfig::profile(ProfileConfig {
        velocity: v_counts * TAU / 400.0,
        ..ProfileConfig::default()
    });
    let mut world = World::new(&cfg, &ch1_only(100), 0).unwrap();
    let edges = run(&mut world, 2e-3, 1000.0);
    assert_eq!(edges.len(), 20_000);
    for (i, e) in edges.iter().enumerate() {
        let c = i as i64 + 1;
        assert_eq!(e.count, c);
        let t = (c as f64 - 0.5) / v_counts;
        assert!((e.time_s - t).abs() < 1e-12, "count {c}: {} vs {t}", e.time_s);
    }
}

/// Beyond the rate the counter follows (issue 11: `velocity = 1e9` hung the first cycle), a
/// step costs one transition carrying the count jumped to, not one per count: the work per
/// cycle is bounded, the count stays right, and the loss is counted.
#[test]
fn beyond_the_counters_rate_transitions_are_lost_and_the_count_jumps() {
    let velocity = 1e9;
    let cfg = PlantConfig::profile(ProfileConfig { velocity, ..ProfileConfig::default() });
    let mut world = World::new(&cfg, &ch1_only(100), 0).unwrap();
    // 1 ms at 1 kHz: 100 steps of 10 µs, 6.4e7 counts.
    let edges = run(&mut world, 1e-3, 1000.0);
    assert!(edges.len() <= 100, "{} transitions", edges.len());
    assert_eq!(world.overspeed(), edges.len() as u64);
    let truth = velocity * 1e-3 * 400.0 / TAU;
    let last = edges.last().unwrap();
    assert!((last.count as f64 - truth).abs() <= 1.0, "{} vs {truth}", last.count);
    assert_eq!(world.counts()[0], last.count);
    assert!(edges.windows(2).all(|w| w[0].time_s <= w[1].time_s));
    // Up to the counter's rate nothing is lost: the test above runs at half of it.
    const { assert!(hw_sim::MAX_EDGE_RATE_HZ >= 2e7) };
}

/// A step shorter than two stamp-clock ticks is refused: the steps per cycle stay bounded.
#[test]
fn a_step_below_the_minimum_is_refused() {
    let mut cfg = PlantConfig::profile(ProfileConfig::default());
    cfg.step = 1e-12;
    let err = World::new(&cfg, &ch1_only(100), 0).unwrap_err();
    assert_eq!(err.key(), "plant.step");
    cfg.step = hw_sim::MIN_STEP_S;
    assert!(World::new(&cfg, &ch1_only(100), 0).is_ok());
}

#[test]
fn cruise_with_ripple_matches_bisection_on_both_channels() {
    // The thesis' 4.2.1 profile; strictly increasing, so each level is crossed once.
    let (v, va, f) = (100.0, 10.0, 200.0);
    let x = |t: f64| v * t + va / (TAU * f) * (TAU * f * t).sin();
    let cfg = PlantConfig::profile(ProfileConfig {
        velocity: v,
        sine: vec![SineTerm {
            amplitude: None,
            velocity_amplitude: Some(va),
            frequency: f,
            phase: 0.0,
        }],
        ..ProfileConfig::default()
    });
    let encoders = EncodersConfig {
        ch1: EncoderConfig::ideal(100, Mount::Motor),
        ch2: Some(EncoderConfig::ideal(5000, Mount::Load)),
    };
    let mut world = World::new(&cfg, &encoders, 0).unwrap();
    let t_end = 0.01;
    let edges = run(&mut world, t_end, 10_000.0);
    for (ch, cpr) in [(0_u8, 400.0), (1, 20_000.0)] {
        let mine: Vec<&Edge> = edges.iter().filter(|e| e.channel == ch).collect();
        let last = (x(t_end) * cpr / TAU + 0.5).floor() as i64;
        assert_eq!(mine.len() as i64, last, "channel {ch}");
        for (i, e) in mine.iter().enumerate() {
            let c = i as i64 + 1;
            assert_eq!(e.count, c);
            let level = (c as f64 - 0.5) * TAU / cpr;
            let (mut lo, mut hi) = (0.0, t_end);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if x(mid) < level {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            assert!((e.time_s - lo).abs() < 1e-11, "ch {ch} count {c}");
        }
    }
    // Merged in time order.
    assert!(edges.windows(2).all(|w| w[0].time_s <= w[1].time_s));
}

#[test]
fn truth_counts_follow_the_profile() {
    let cfg =
        PlantConfig::profile(ProfileConfig { x0: 0.3, velocity: 2.0, ..ProfileConfig::default() });
    let mut world = World::new(&cfg, &ch1_only(100), 0).unwrap();
    world.advance(0.5, 0.0, &mut |_| {});
    let expected = (0.3 + 1.0) * 400.0 / TAU;
    assert!((world.truth_counts()[0] - expected).abs() < 1e-9);
    assert_eq!(world.counts()[0], (expected + 0.5).floor() as i64);
}

#[test]
fn jittered_edges_stay_in_order_and_never_precede_a_freeze() {
    let mut encoders = EncodersConfig {
        ch1: EncoderConfig::ideal(100, Mount::Motor),
        ch2: Some(EncoderConfig::ideal(5000, Mount::Load)),
    };
    for ch in [Some(&mut encoders.ch1), encoders.ch2.as_mut()].into_iter().flatten() {
        ch.jitter = Some(Jitter { sigma: 2e-6, seed: None });
    }
    let cfg = PlantConfig::profile(ProfileConfig { velocity: 50.0, ..ProfileConfig::default() });
    let mut world = World::new(&cfg, &encoders, 7).unwrap();
    let mut all = Vec::new();
    let mut t_prev = 0.0;
    for k in 1..=200 {
        let t = k as f64 * 1e-4;
        let mut edges = Vec::new();
        world.advance(t, 0.0, &mut |e| edges.push(e));
        assert!(edges.iter().all(|e| e.time_s >= t_prev && e.time_s <= t), "cycle {k}");
        t_prev = t;
        all.extend(edges);
    }
    assert!(all.windows(2).all(|w| w[0].time_s <= w[1].time_s));
    for ch in [0, 1] {
        let counts: Vec<i64> = all.iter().filter(|e| e.channel == ch).map(|e| e.count).collect();
        assert!(counts.windows(2).all(|w| w[1] == w[0] + 1), "channel {ch} counts in order");
        assert_eq!(*counts.last().unwrap(), world.counts()[ch as usize]);
    }
    // The noise is there: channel 1's stamps are not the ideal (c - 0.5) / v.
    let k = 400.0 / TAU;
    let off: f64 = all
        .iter()
        .filter(|e| e.channel == 0)
        .map(|e| (e.time_s - (e.count as f64 - 0.5) / (50.0 * k)).abs())
        .fold(0.0, f64::max);
    assert!(off > 1e-6 && off <= 8e-6 + 1e-9, "largest offset {off}");
}
