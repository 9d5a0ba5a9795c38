//! Freeze atomicity: one freeze latches a consistent set, whatever happens until the next.

use crate::device_support;

use device_support::*;
use hw_sim::{register_map as reg, DeviceConfig, MicroGiant};

#[test]
fn reads_before_the_first_freeze_are_zero() {
    let mut s = sim(DeviceConfig::default(), rising(&[1_000, 2_000]));
    s.advance_to(0.001);
    assert_eq!(stamps(s.device_mut(), 0), [(0, 0); 5]);
    assert_eq!(counter(s.device_mut(), 0), 0);
    assert_eq!(system_time(s.device_mut()), 0);
    assert_eq!(s.device().counter(0), Some(2), "the live counter has moved");
}

#[test]
fn edges_after_a_freeze_do_not_change_reads_until_the_next_freeze() {
    let ticks: Vec<u64> = (1..=20).map(|k| 1_000 * k).collect();
    let mut s = sim(DeviceConfig::default(), rising(&ticks));
    s.advance_to(at_tick(7_500));
    freeze(s.device_mut());
    let first = stamps(s.device_mut(), 0);
    let expected = [(7, 7_000), (6, 6_000), (5, 5_000), (4, 4_000), (3, 3_000)];
    assert_eq!(first, expected);
    assert_eq!(system_time(s.device_mut()), 7_500);

    // Edges keep arriving while the host reads register by register.
    let dev_reads = |s: &mut hw_sim::Simulator<hw_sim::ScriptedPlant>| {
        let dev: &mut MicroGiant = s.device_mut();
        (dev.get_long(reg::stamp_count(0, 0)).unwrap(), stamps(dev, 0), counter(dev, 0))
    };
    for t in [8_500, 12_500, 15_500] {
        s.advance_to(at_tick(t));
        let (count1, all, qd) = dev_reads(&mut s);
        assert_eq!(count1, 7);
        assert_eq!(all, expected);
        assert_eq!(qd, 7);
        assert_eq!(system_time(s.device_mut()), 7_500);
    }

    freeze(s.device_mut());
    assert_eq!(
        stamps(s.device_mut(), 0),
        [(15, 15_000), (14, 14_000), (13, 13_000), (12, 12_000), (11, 11_000)]
    );
    assert_eq!(counter(s.device_mut(), 0), 15);
    assert_eq!(system_time(s.device_mut()), 15_500);
}

#[test]
fn system_time_is_the_stamp_clock_at_the_freeze() {
    let mut s = sim(DeviceConfig::default(), Vec::new());
    s.advance_to(0.25);
    freeze(s.device_mut());
    assert_eq!(system_time(s.device_mut()), 5_000_000);
}

#[test]
fn status_bits_report_new_and_overrun_between_freezes() {
    let new = reg::STATUS_NEW;
    let overrun = reg::STATUS_OVERRUN;
    let ticks: Vec<u64> = [1, 2, 3, 4, 5, 6, 10].iter().map(|k| 1_000 * k).collect();
    let mut s = sim(DeviceConfig::default(), rising(&ticks));
    let status = |s: &mut hw_sim::Simulator<hw_sim::ScriptedPlant>| {
        s.device_mut().get_word(reg::TS_STATUS[0]).unwrap() & (new | overrun)
    };

    s.advance_to(at_tick(1_500));
    freeze(s.device_mut());
    assert_eq!(status(&mut s), new);

    s.advance_to(at_tick(1_700));
    freeze(s.device_mut());
    assert_eq!(status(&mut s), 0, "nothing stored since the previous freeze");

    s.advance_to(at_tick(6_500));
    assert_eq!(status(&mut s), 0, "status bits are frozen too");
    freeze(s.device_mut());
    assert_eq!(status(&mut s), new, "five stored: all still in the registers");

    s.advance_to(at_tick(10_500));
    freeze(s.device_mut());
    assert_eq!(status(&mut s), new);

    let ticks: Vec<u64> = (1..=6).map(|k| 1_000 * k).collect();
    let mut s = sim(DeviceConfig::default(), rising(&ticks));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(status(&mut s), new | overrun, "six stored between freezes: one lost");
}
