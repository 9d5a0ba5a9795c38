//! A published estimate is never silently wrong: a stuck system-time register (the freeze
//! time stands still) is flagged TIME_STUCK and the estimate falls back to the count, so its
//! error never exceeds the plain count's by more than 0.05 counts; the episode is reported
//! once, with its length, not once per cycle. A stamped count jump is never fitted across.

use crate::common;

use daemon::{Event, MemoryPublisher, FLAG_TIME_STUCK};
use hw_sim::register_map::SYSTEM_TIME_LO;
use hw_sim::{Fault, FaultSchedule, FaultTrigger};

fn stuck_time_loop(
    velocity: f64,
) -> (
    daemon::ServoLoop<daemon::VirtualDevice, MemoryPublisher, daemon::VirtualTimer>,
    crossbeam_channel::Receiver<Event>,
) {
    let faults = FaultSchedule::none().with(
        FaultTrigger::Time { start_s: 0.2005, duration_s: 0.1 },
        Fault::StuckRegister { addr: SYSTEM_TIME_LO },
    );
    let (tx, rx) = crossbeam_channel::bounded(4096);
    let servo =
        common::constant_loop(velocity, faults, "", MemoryPublisher::new(4)).with_events(tx);
    (servo, rx)
}

#[test]
fn a_stuck_system_time_register_is_flagged_and_the_estimate_falls_back_to_the_count() {
    for velocity in [317.0, 1234.5, 4321.0] {
        let (mut servo, rx) = stuck_time_loop(velocity);
        let mut flagged = 0;
        let mut worst_excess: f64 = 0.0;
        for _ in 0..500 {
            let s = servo.run_cycle().sample;
            let truth = servo.device().bus().simulator().plant().truth_counts()[0];
            let fit = (s.position - truth).abs();
            let count = (s.count as f64 - truth).abs();
            if s.flags & FLAG_TIME_STUCK != 0 {
                flagged += 1;
                assert_eq!(s.position, s.count as f64, "cycle {}", s.cycle);
            }
            // Before, during and after the episode.
            worst_excess = worst_excess.max(fit - count);
        }
        assert!(
            worst_excess <= 0.05,
            "{velocity} counts/s: the estimate was {worst_excess} counts worse than the count"
        );
        // 100 ms at 1 kHz (the first stuck freeze still advanced from the one before).
        assert!((99..=100).contains(&flagged), "{flagged} cycles flagged");
        let stats = servo.stats();
        assert_eq!(stats.time_stuck_cycles, flagged);
        assert_eq!(stats.time_stuck_episodes, 1);
        let events: Vec<_> = rx.try_iter().collect();
        let began = events.iter().filter(|e| matches!(e, Event::TimeStuck { .. })).count();
        let ended: Vec<_> = events
            .iter()
            .filter_map(|e| match e {
                Event::TimeStuckEnded { cycles, .. } => Some(*cycles),
                _ => None,
            })
            .collect();
        assert_eq!(began, 1, "one event when it begins, not one per cycle");
        assert_eq!(ended, [flagged], "one event when it ends, with its length");
    }
}

#[test]
fn a_stuck_counter_is_reported_once_per_episode_not_once_per_cycle() {
    let faults = FaultSchedule::none().with(
        FaultTrigger::Time { start_s: 0.2005, duration_s: 0.1 },
        Fault::StuckRegister { addr: hw_sim::register_map::QD_COUNTER[0] },
    );
    let (tx, rx) = crossbeam_channel::bounded(4096);
    let mut servo =
        common::constant_loop(1500.0, faults, "", MemoryPublisher::new(4)).with_events(tx);
    let glitched = (0..500)
        .filter(|_| servo.run_cycle().sample.flags & daemon::FLAG_GLITCH != 0)
        .count() as u64;
    assert!(glitched >= 50, "the stuck counter was flagged: {glitched}");
    let events: Vec<_> = rx.try_iter().collect();
    let began = events.iter().filter(|e| matches!(e, Event::Glitch { .. })).count();
    let ended: u64 = events
        .iter()
        .filter_map(|e| match e {
            Event::GlitchEnded { cycles, .. } => Some(*cycles),
            _ => None,
        })
        .sum();
    assert!(began <= 2, "{began} glitch events for {glitched} glitching cycles");
    assert_eq!(ended, glitched, "the episodes' lengths add up to the flagged cycles");
}

/// A stamped count jump (a glitch: the counter moved 10 counts in one stored transition) is
/// not fitted across: the estimator's history restarts at it, as the recording marks it
/// `gap = 1` and `stamp-lab replay` restarts there. Every estimate after it uses only stamps
/// from the jump on (two transitions a cycle at 2000 counts/s).
#[test]
fn a_stamped_count_jump_restarts_the_fit() {
    let faults = common::glitch(0.4, 0.001, 10, true);
    let mut servo = common::constant_loop(2000.0, faults, "", MemoryPublisher::new(4));
    let mut jumped_at = None;
    let mut last_count = None;
    for _ in 0..600 {
        let s = servo.run_cycle().sample;
        if last_count.is_some_and(|c: i64| s.count - c > 5) && jumped_at.is_none() {
            jumped_at = Some(s.cycle);
        }
        last_count = Some(s.count);
        if let Some(j) = jumped_at.filter(|j| s.cycle < j + 6) {
            // At most the jump's stamp and two a cycle since.
            let since = 1 + 2 * (s.cycle - j);
            assert!(
                u64::from(s.quality.stamps_used) <= since,
                "cycle {} (jump at {j}): {} stamps used",
                s.cycle,
                s.quality.stamps_used
            );
        }
    }
    // Without the restart the fit used 3 stamps at the jump's cycle and 6 at the next.
    assert!(jumped_at.is_some_and(|j| j >= 400), "{jumped_at:?}");
}
