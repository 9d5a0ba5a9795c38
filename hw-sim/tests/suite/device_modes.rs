//! Storage modes against hand-computed register contents: normal, skip, delay, enable.

use crate::device_support;

use device_support::*;
use hw_sim::{register_map as reg, ChannelConfig, DeviceConfig, DeviceError, StorageMode};

fn config_ch1(mode: StorageMode, skip_delay: u16) -> DeviceConfig {
    let mut config = DeviceConfig::default();
    config.channels[0] = ChannelConfig { mode, skip_delay, enabled: true };
    config
}

#[test]
fn normal_mode_stores_every_transition_newest_in_register_1() {
    // Up, up, up, down, up, up: the reversal is stored like any other transition.
    let edges = vec![
        edge(0, 20_000, 1),
        edge(0, 50_000, 2),
        edge(0, 60_000, 3),
        edge(0, 85_000, 2),
        edge(0, 100_000, 3),
        edge(0, 120_000, 4),
    ];
    let mut s = sim(DeviceConfig::default(), edges);
    s.advance_to(0.007);
    freeze(s.device_mut());
    assert_eq!(
        stamps(s.device_mut(), 0),
        [(4, 120_000), (3, 100_000), (2, 85_000), (3, 60_000), (2, 50_000)]
    );
    assert_eq!(counter(s.device_mut(), 0), 4);
}

#[test]
fn fewer_than_five_transitions_leave_the_older_registers_zero() {
    let mut s = sim(DeviceConfig::default(), rising(&[1_000, 2_000]));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0), [(2, 2_000), (1, 1_000), (0, 0), (0, 0), (0, 0)]);
}

#[test]
fn skip_mode_stores_every_s_plus_first_transition() {
    // s = 3, as in the thesis experiment: transitions 1, 5, 9, 13 are stored.
    let ticks: Vec<u64> = (1..=14).map(|k| 1_000 * k).collect();
    let mut s = sim(config_ch1(StorageMode::Skip, 3), rising(&ticks));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(
        stamps(s.device_mut(), 0),
        [(13, 13_000), (9, 9_000), (5, 5_000), (1, 1_000), (0, 0)]
    );
    assert_eq!(counter(s.device_mut(), 0), 14, "the counter counts every transition");
}

#[test]
fn skip_mode_set_through_registers_like_the_seed_program() {
    let ticks: Vec<u64> = (1..=8).map(|k| 1_000 * k).collect();
    let mut s = sim(DeviceConfig::default(), rising(&ticks));
    let dev = s.device_mut();
    dev.put_word(reg::TRIGGER_MODE[0], reg::MODE_SKIP).unwrap();
    dev.put_word(reg::SKIP_DELAY[0], 1).unwrap();
    assert_eq!(dev.get_word(reg::TRIGGER_MODE[0]), Ok(reg::MODE_SKIP));
    assert_eq!(dev.get_word(reg::SKIP_DELAY[0]), Ok(1));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0), [(7, 7_000), (5, 5_000), (3, 3_000), (1, 1_000), (0, 0)]);
}

#[test]
fn delay_mode_ignores_transitions_for_the_delay_then_stores_the_next() {
    // 4 × 25 µs = 100 µs = 2000 ticks. Transitions every 600 ticks from tick 1000:
    // transitions 1, 5 and 9 are stored: 1000 (→ 3000), 3400 (→ 5400), 5800 (→ 7800).
    let ticks: Vec<u64> = (0..10).map(|k| 1_000 + 600 * k).collect();
    let mut s = sim(config_ch1(StorageMode::Delay, 4), rising(&ticks));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0), [(9, 5_800), (5, 3_400), (1, 1_000), (0, 0), (0, 0)]);
}

#[test]
fn delay_mode_stores_a_transition_exactly_at_the_end_of_the_delay() {
    let mut s = sim(config_ch1(StorageMode::Delay, 4), rising(&[1_000, 2_999, 3_000, 4_999]));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..2], [(3, 3_000), (1, 1_000)]);
}

#[test]
fn delay_resolution_comes_from_the_config() {
    // The manual's 102.4 µs: one unit is 2048 ticks.
    let mut config = config_ch1(StorageMode::Delay, 1);
    config.delay_resolution_s = 102.4e-6;
    let mut s = sim(config, rising(&[1_000, 3_047, 3_048, 5_095, 5_096]));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..3], [(5, 5_096), (3, 3_048), (1, 1_000)]);
}

#[test]
fn a_disabled_channel_counts_but_stores_nothing_until_enabled() {
    let mut config = DeviceConfig::default();
    config.channels[0].enabled = false;
    let mut s = sim(config, rising(&[1_000, 2_000, 3_000, 4_000]));
    s.advance_to(at_tick(2_500));
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[0], (0, 0));
    assert_eq!(counter(s.device_mut(), 0), 2);
    // The seed's sequence: write 0x0004, then set the enable bit.
    s.device_mut().put_word(reg::TS_STATUS[0], 0x0004).unwrap();
    s.device_mut().set_bits_word(reg::TS_STATUS[0], reg::STATUS_ENABLE).unwrap();
    assert_eq!(s.device_mut().get_word(reg::TS_STATUS[0]), Ok(0x0005));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..3], [(4, 4_000), (3, 3_000), (0, 0)]);
}

#[test]
fn channels_stamp_independently() {
    let edges = vec![edge(0, 1_000, 1), edge(1, 1_500, -1), edge(1, 1_700, -2), edge(0, 2_000, 2)];
    let mut config = DeviceConfig::default();
    config.channels[1] = ChannelConfig { mode: StorageMode::Skip, skip_delay: 1, enabled: true };
    let mut s = sim(config, edges);
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..3], [(2, 2_000), (1, 1_000), (0, 0)]);
    assert_eq!(stamps(s.device_mut(), 1)[..2], [(u32::MAX, 1_500), (0, 0)]);
    assert_eq!(counter(s.device_mut(), 1), (-2i32) as u32);
}

#[test]
fn an_invalid_trigger_mode_is_refused_and_the_mode_kept() {
    let mut s = sim(config_ch1(StorageMode::Skip, 2), Vec::new());
    let dev = s.device_mut();
    let addr = reg::TRIGGER_MODE[0];
    assert_eq!(dev.put_word(addr, 3), Err(DeviceError::InvalidValue { addr, value: 3 }));
    assert_eq!(dev.get_word(addr), Ok(reg::MODE_SKIP));
}
