//! The device's 32-bit counter and 50-bit stamp clock wrap; the estimate must not notice.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{
    CountUnwrapper, FitConfig, PositionEstimator, RawPair, RegisterDecoder, Sample, TickUnwrapper,
    TimeStampEstimator, Transition, TriggerMode, REGISTER_DEPTH,
};
use support::*;

const STAMP_MASK: u64 = (1 << 50) - 1;

/// A five-deep register file as the device keeps it: newest first.
struct Registers {
    pairs: [RawPair; REGISTER_DEPTH],
}

impl Registers {
    fn store(&mut self, t: u64, count: i64) {
        self.pairs.copy_within(0..REGISTER_DEPTH - 1, 1);
        self.pairs[0] = RawPair { count: count as u32, stamp: t & STAMP_MASK };
    }
}

#[test]
fn unwrappers_follow_values_across_the_wrap_and_slightly_behind() {
    let mut t = TickUnwrapper::new();
    let start = (1u64 << 50) - 10;
    assert_eq!(t.unwrap(start), start as i64);
    assert_eq!(t.unwrap(5), start as i64 + 15);
    // An older register, read after a newer one, unwraps behind it.
    assert_eq!(t.unwrap((1u64 << 50) - 2), start as i64 + 8);
    let mut c = CountUnwrapper::new();
    assert_eq!(c.unwrap_signed(u64::from(u32::MAX)), -1);
    assert_eq!(c.unwrap(2), 2);
    assert_eq!(c.unwrap(u64::from(u32::MAX - 1)), -2);
    assert_eq!(c.unwrap(0x8000_0000), 0x8000_0000);
    assert_eq!(c.unwrap(0xC000_0000), 0xC000_0000);
    assert_eq!(c.unwrap(0x0000_0010), 0x1_0000_0010);
}

#[test]
fn register_decoder_yields_each_transition_once_oldest_first() {
    let mut regs = Registers { pairs: [RawPair::default(); REGISTER_DEPTH] };
    let mut dec = RegisterDecoder::new();
    let mut out = [Transition::default(); REGISTER_DEPTH];
    for k in 1..=3 {
        regs.store(100 * k, k as i64);
    }
    let d = dec.decode(&regs.pairs, &mut out).unwrap();
    // Two empty registers at t = 0 come first, then the three stamps.
    let got: Vec<u64> = out[..d.new].iter().map(|t| t.t).collect();
    assert_eq!(got, vec![0, 100, 200, 300]);
    regs.store(400, 4);
    let d = dec.decode(&regs.pairs, &mut out).unwrap();
    assert_eq!((d.new, d.overflow), (1, false));
    assert_eq!(out[0], Transition { t: 400, count: 4 });
    let d = dec.decode(&regs.pairs, &mut out).unwrap();
    assert_eq!(d.new, 0);
    for k in 5..=12 {
        regs.store(100 * k, k as i64);
    }
    let d = dec.decode(&regs.pairs, &mut out).unwrap();
    assert_eq!((d.new, d.overflow), (5, true));
    assert_eq!(out[0].t, 800);
}

#[test]
fn estimate_is_seamless_across_both_wraps() {
    // Start the stamp clock 5 ms before its 50-bit wrap and the counter 200 counts below
    // its 32-bit wrap; run 20 ms at ~25,000 counts/s through both.
    let epoch = (1u64 << 50) - 100_000;
    let count0 = (1i64 << 31) - 200;
    let (xr, vr) = ripple(400.0, 40.0, 200.0);
    let x = move |t: f64| count0 as f64 + xr(t);
    let all = exact_transitions(&x, 0.0, 0.02, 1e-6);
    let st = stored(&all, TriggerMode::Normal, epoch);
    let cfg = FitConfig { order: 3, stamps: 5, ..FitConfig::fixed(2, 3) };
    let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
    let mut dec = RegisterDecoder::new();
    let mut regs = Registers { pairs: [RawPair::default(); REGISTER_DEPTH] };
    // Prime with the state before the run so empty registers are not taken as stamps.
    for k in 0..REGISTER_DEPTH as u64 {
        regs.store(epoch - 1000 + k, count0);
    }
    let mut out = [Transition::default(); REGISTER_DEPTH];
    dec.decode(&regs.pairs, &mut out).unwrap();
    let mut next = 0;
    let mut worst: f64 = 0.0;
    for ts in sample_times(0.002, 10_000.0, 170) {
        let tick = latch(ts, epoch);
        while next < st.len() && st[next].t <= tick {
            regs.store(st[next].t, st[next].count);
            next += 1;
        }
        let d = dec.decode(&regs.pairs, &mut out).unwrap();
        for tr in &out[..d.new] {
            est.push(*tr).unwrap();
        }
        let freeze = dec.unwrap_time(tick & STAMP_MASK).unwrap();
        assert_eq!(freeze, tick, "freeze time unwrapped wrong");
        let k = all.partition_point(|e| latch(e.t, epoch) <= tick);
        let count = dec.unwrap_count(all[k - 1].count as u32);
        assert_eq!(count, all[k - 1].count, "count unwrapped wrong");
        let e = est.estimate(Sample { t: freeze, count, horizon: 0 });
        let t_true = (tick - epoch) as f64 / CLOCK_HZ;
        worst = worst.max((x(t_true) - e.position).abs());
        let _ = vr;
    }
    assert!(st.iter().any(|s| s.t > 1 << 50), "the run did not cross the stamp wrap");
    assert!(all.iter().any(|e| e.count > i64::from(i32::MAX)), "nor the counter wrap");
    assert!(worst < 0.01, "worst error {worst} counts across the wraps");
}
