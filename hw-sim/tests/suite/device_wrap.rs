//! Counter wrap at 2^32, stamp clock wrap at 2^50, and clock drift.

use crate::device_support;

use device_support::*;
use hw_sim::{register_map as reg, DeviceConfig, Edge, StoredTransition};

const WRAP_50: u64 = 1 << 50;

fn tapped() -> DeviceConfig {
    DeviceConfig { tap_capacity: 64, ..DeviceConfig::default() }
}

#[test]
fn the_counter_wraps_at_2_pow_32_in_the_registers_but_not_in_the_tap() {
    let top = 1i64 << 32;
    let edges = vec![edge(0, 1_000, top - 1), edge(0, 2_000, top), edge(0, 3_000, top + 1)];
    let mut s = sim(tapped(), edges);
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..3], [(1, 3_000), (0, 2_000), (u32::MAX, 1_000)]);
    assert_eq!(counter(s.device_mut(), 0), 1);
    let mut out = Vec::new();
    s.device_mut().take_stored(&mut out).unwrap();
    let counts: Vec<i64> = out.iter().map(|t| t.count).collect();
    assert_eq!(counts, [top - 1, top, top + 1]);
}

#[test]
fn negative_counts_wrap_to_twos_complement() {
    let mut s = sim(DeviceConfig::default(), vec![edge(0, 1_000, -1), edge(0, 2_000, -2)]);
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..2], [(0xFFFF_FFFE, 2_000), (0xFFFF_FFFF, 1_000)]);
}

#[test]
fn the_stamp_clock_wraps_at_2_pow_50_in_the_registers_but_not_in_the_tap() {
    let config = DeviceConfig { start_tick: WRAP_50 - 1_000, ..tapped() };
    let mut s = sim(config, rising(&[500, 1_500]));
    s.advance_to(at_tick(2_000));
    freeze(s.device_mut());
    let got = stamps(s.device_mut(), 0);
    assert_eq!(got[..2], [(2, 500), (1, WRAP_50 - 500)]);
    let dev = s.device_mut();
    assert_eq!(dev.get_long(reg::stamp_hi(0, 1)), Ok(0x3_FFFF), "bits 49..32 in the hi word");
    assert_eq!(dev.get_long(reg::stamp_lo(0, 1)), Ok(0xFFFF_FE0C));
    assert_eq!(dev.get_long(reg::stamp_hi(0, 0)), Ok(0));
    assert_eq!(system_time(dev), 1_000);
    let mut out = Vec::new();
    dev.take_stored(&mut out).unwrap();
    assert_eq!(
        out,
        [
            StoredTransition { channel: 0, tick: WRAP_50 - 500, count: 1 },
            StoredTransition { channel: 0, tick: WRAP_50 + 500, count: 2 },
        ]
    );
}

#[test]
fn drift_scales_the_stamp_clock_against_true_time() {
    // 1.0000000125 s is a quarter tick past a whole number of ticks at ±100 ppm and -50 ppm.
    let t = 1.000_000_012_5;
    let cases = [
        (0.0, 20_000_000, 30_000_000),
        (100.0, 20_002_000, 30_003_000),
        (-50.0, 19_999_000, 29_998_500),
    ];
    for (ppm, expected, frozen_at) in cases {
        let config = DeviceConfig { drift_ppm: ppm, start_tick: 7, ..tapped() };
        let edges = vec![Edge { channel: 0, time_s: t, count: 1 }];
        let mut s = sim(config, edges);
        s.advance_to(1.5 + 0.25 / 20e6);
        freeze(s.device_mut());
        assert_eq!(stamps(s.device_mut(), 0)[0], (1, 7 + expected), "{ppm} ppm");
        assert_eq!(system_time(s.device_mut()), 7 + frozen_at, "{ppm} ppm");
    }
}
