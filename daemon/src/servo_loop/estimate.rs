//! The estimate of a cycle: decode the snapshot, feed the estimator, never publish a
//! silently wrong value (stuck time, non-finite, glitch), the model's corrections and the
//! analog interpolation.

use estimator::{
    lines_to_counts, AnalogFlags, Estimate, Flags, PositionEstimator, Sample, Transition,
    TriggerMode, REGISTER_DEPTH,
};
use microgiant::STATUS_OVERRUN;

use super::{send, ServoLoop};
use crate::device::Device;
use crate::episode::Edge;
use crate::events::Event;
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{
    EstimateSample, SampleQuality, FLAG_GLITCH, FLAG_LOST_STAMPS, FLAG_NOT_FINITE, FLAG_TIME_STUCK,
    NO_AGE,
};

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// Decodes the snapshot, feeds the estimator and estimates (`volts`: this cycle's
    /// command, for the model's operating condition).
    pub(super) fn process_snapshot(
        &mut self,
        cycle: u64,
        volts: f64,
        flags: &mut u32,
    ) -> EstimateSample {
        let ch = self.s.estimate_channel;
        let regs = self.snapshot.channels[ch];
        let dec = &mut self.decoders[ch];
        let freeze_ticks = dec.unwrap_time(self.snapshot.system_time).unwrap_or(0);
        let mut new = [Transition::default(); REGISTER_DEPTH];
        let decoded = dec.decode(&regs.pairs, &mut new);
        let count = dec.unwrap_count(regs.counter);
        let n = match decoded {
            Ok(d) => {
                if d.overflow {
                    // Transitions were lost before these: never fit across the loss (the
                    // recording marks it `gap = 1`, and the replay restarts there too).
                    self.estimator.reset();
                }
                d.new
            }
            Err(_) => {
                *flags |= FLAG_GLITCH;
                0
            }
        };
        if regs.status & STATUS_OVERRUN != 0 {
            *flags |= FLAG_LOST_STAMPS;
            self.counters.lost_stamp_cycles += 1;
        }
        let mut previous = self.newest_stamp_count;
        for tr in new.iter().take(n) {
            if self.jumps(previous, tr.count) {
                // Transitions were not stored (a glitch, a counter that moved on unstamped):
                // the recording marks this one `gap = 1` and the replay restarts at it, so
                // the live fit restarts too, never fitting across the jump.
                self.estimator.reset();
            }
            previous = Some(tr.count);
            if self.estimator.push(*tr).is_err() {
                *flags |= FLAG_GLITCH;
            }
        }
        self.detect_glitch(cycle, count, &new[..n], flags);
        let reference_count = self
            .s
            .reference_channel
            .map_or(0, |r| self.decoders[r].unwrap_count(self.snapshot.channels[r].counter));
        self.raw_counts = [0; 2];
        self.raw_counts[ch] = count;
        if let Some(r) = self.s.reference_channel {
            self.raw_counts[r] = reference_count;
        }
        self.raw_new = [0; 2];
        self.raw_new[ch] = n as u8;
        self.raw_freeze_ticks = freeze_ticks;
        let e = self.checked_estimate(cycle, freeze_ticks, count, volts, flags);
        self.last_position = e.position;
        let mut sample = EstimateSample {
            cycle,
            freeze_ticks,
            position: e.position,
            velocity: e.velocity,
            acceleration: e.acceleration,
            count,
            reference_count,
            reference_valid: u8::from(self.s.reference_channel.is_some()),
            quality: SampleQuality {
                residual: e.quality.residual,
                age_ticks: e.quality.age,
                stamps_used: e.quality.stamps_used,
                order: e.quality.order,
                _reserved: [0; 6],
            },
            flags: e.quality.flags.bits(),
            ..EstimateSample::default()
        };
        self.interpolate(count, &mut sample);
        sample
    }

    /// The estimate, never silently wrong: a freeze time that did not advance (a stuck
    /// system-time register) gives the plain count with the last velocity, flagged
    /// [`FLAG_TIME_STUCK`]; a non-finite estimate gives the plain count at rest, flagged
    /// [`FLAG_NOT_FINITE`]. Each is reported once per episode.
    pub(super) fn checked_estimate(
        &mut self,
        cycle: u64,
        freeze_ticks: u64,
        count: i64,
        volts: f64,
        flags: &mut u32,
    ) -> Estimate {
        let stuck = self.last_freeze_ticks.is_some_and(|t| freeze_ticks <= t);
        self.last_freeze_ticks =
            Some(self.last_freeze_ticks.map_or(freeze_ticks, |t| t.max(freeze_ticks)));
        let edge = self.time_stuck.observe(stuck);
        self.report(
            edge,
            cycle,
            |cycle| Event::TimeStuck { cycle },
            |cycle, cycles| Some(Event::TimeStuckEnded { cycle, cycles }),
        );
        let mut e = if stuck {
            *flags |= FLAG_TIME_STUCK;
            // The stamps still are right, but the time to extrapolate to is not: the count
            // is all there is; the last velocity is the best guess of the motion.
            let mut e = Estimate::from_count(count, Flags::NO_STAMPS);
            e.velocity = self.last_velocity;
            e
        } else {
            self.estimate(Sample { t: freeze_ticks, count, horizon: self.s.horizon_ticks }, volts)
        };
        let finite = is_finite(&e);
        let edge = self.not_finite.observe(!finite);
        self.report(edge, cycle, |cycle| Event::NotFinite { cycle }, |_, _| None);
        e = finite_or_count(e, count, flags);
        self.last_velocity = e.velocity;
        e
    }

    /// Sends the event of an episode's edge, if it has one.
    pub(super) fn report(
        &mut self,
        edge: Edge,
        cycle: u64,
        began: impl Fn(u64) -> Event,
        ended: impl Fn(u64, u64) -> Option<Event>,
    ) {
        let event = match edge {
            Edge::Same => None,
            Edge::Began => Some(began(cycle)),
            Edge::Ended { cycles } => ended(cycle, cycles),
        };
        if let Some(event) = event {
            send(&self.events, &mut self.counters, event);
        }
    }

    /// The analog interpolation of this freeze's ADC samples, into `sample`.
    #[inline]
    pub(super) fn interpolate(&mut self, count: i64, sample: &mut EstimateSample) {
        let Some(a) = &mut self.analog else {
            return;
        };
        let e = a.update(self.snapshot.adc, count);
        let k = a.config().first_quadrant_count;
        sample.analog_position = lines_to_counts(e.position, k);
        sample.analog_rough = lines_to_counts(e.rough, k);
        sample.analog_flags = e.flags.bits();
        sample.analog_enabled = 1;
    }

    /// The estimate for `sample`, with the model's corrections when there is one; then the
    /// model's operating history takes this cycle (its estimate and `volts`).
    #[inline]
    pub(super) fn estimate(&mut self, sample: Sample, volts: f64) -> Estimate {
        let Some(m) = &mut self.model else {
            return self.estimator.estimate(sample);
        };
        let op = model_estimator::operating(&m.operating);
        let mut e = self.estimator.estimate_corrected(sample, m.model.corrections(), &op);
        let origin = *m.origin.get_or_insert(sample.t);
        let seconds = sample.t.saturating_sub(origin) as f64 / m.clock_hz;
        // The raw velocity, so the corrections do not feed on themselves.
        let raw = m.model.corrections().uncorrected_velocity(&op, e.velocity);
        // What the estimator has no input for (drift, the twist's rate), bounded and flagged
        // as its own corrections are: replay's function.
        model_estimator::add_after_estimate(
            &mut e,
            m.model.terms(),
            m.model.corrections(),
            seconds,
            &m.operating,
        );
        m.operating.observe(raw, volts);
        e
    }

    /// Whether a stored transition to `count` after one to `previous` skipped transitions the
    /// trigger mode stores (more than its step apart; the recorder's test for `gap = 1`).
    fn jumps(&self, previous: Option<i64>, count: i64) -> bool {
        match (previous, self.s.fit.mode.max_step()) {
            (Some(p), Some(max)) => p.abs_diff(count) > max,
            _ => false,
        }
    }

    /// A count jump beyond the glitch limit, or (normal mode, where every transition is
    /// stamped) a counter that disagrees with the newest stamp's count.
    pub(super) fn detect_glitch(
        &mut self,
        cycle: u64,
        count: i64,
        new: &[Transition],
        flags: &mut u32,
    ) {
        let jumped =
            self.last_count.is_some_and(|last| count.abs_diff(last) > self.s.glitch_counts);
        if let Some(t) = new.last() {
            self.newest_stamp_count = Some(t.count);
        }
        let unstamped = self.s.fit.mode == TriggerMode::Normal
            && self.newest_stamp_count.is_some_and(|c| c != count);
        self.last_count = Some(count);
        let glitched = jumped || unstamped;
        if glitched {
            *flags |= FLAG_GLITCH;
            self.counters.glitches += 1;
        }
        // A stuck counter glitches every cycle: one event at each end of the episode.
        let edge = self.glitching.observe(glitched);
        self.report(
            edge,
            cycle,
            |cycle| Event::Glitch { cycle },
            |cycle, cycles| Some(Event::GlitchEnded { cycle, cycles }),
        );
    }

    /// The sample of a cycle without a device: last position, no motion.
    pub(super) fn failed_sample(&mut self, cycle: u64) -> EstimateSample {
        EstimateSample {
            cycle,
            // Time never goes back in the stream: the last freeze time seen.
            freeze_ticks: self.raw_freeze_ticks,
            position: self.last_position,
            count: self.last_count.unwrap_or(0),
            quality: SampleQuality { age_ticks: NO_AGE, ..SampleQuality::default() },
            flags: (Flags::NO_STAMPS | Flags::NO_VELOCITY).bits(),
            // No ADC samples either: the analog position is flagged as not measured.
            analog_position: self.last_position,
            analog_rough: self.last_position,
            analog_flags: if self.analog.is_some() { AnalogFlags::INVALID.bits() } else { 0 },
            analog_enabled: u8::from(self.analog.is_some()),
            ..EstimateSample::default()
        }
    }
}

/// Whether every published quantity of `e` is a number.
fn is_finite(e: &Estimate) -> bool {
    e.position.is_finite() && e.velocity.is_finite() && e.acceleration.is_finite()
}

/// `e` when it is finite; otherwise the plain count at rest, with [`FLAG_NOT_FINITE`] added
/// to `flags`: a NaN or an infinity never reaches a controller.
fn finite_or_count(e: Estimate, count: i64, flags: &mut u32) -> Estimate {
    if is_finite(&e) {
        return e;
    }
    *flags |= FLAG_NOT_FINITE;
    Estimate::from_count(count, Flags::NO_STAMPS | Flags::NO_VELOCITY)
}

#[cfg(test)]
mod tests {
    use super::finite_or_count;
    use crate::servo_loop::fake::test_loop;
    use crate::servo_loop::LoopSettings;
    use shm_schema::{FLAG_GLITCH, FLAG_TIME_STUCK};

    #[test]
    fn a_freeze_time_that_does_not_advance_is_flagged_time_stuck() {
        let mut servo = test_loop(LoopSettings::default(), None);
        let first = servo.run_cycle().sample;
        assert_eq!(first.flags & FLAG_TIME_STUCK, 0);
        servo.device_mut().step = 0;
        let stuck = servo.run_cycle().sample;
        assert_ne!(stuck.flags & FLAG_TIME_STUCK, 0);
        // The plain count: nothing to extrapolate with.
        assert_eq!(stuck.position, stuck.count as f64);
        assert_eq!(servo.stats().time_stuck_episodes, 1);
    }

    #[test]
    fn a_count_jump_beyond_the_glitch_limit_is_flagged() {
        let s = LoopSettings { glitch_counts: 100, ..LoopSettings::default() };
        let mut servo = test_loop(s, None);
        servo.run_cycle();
        servo.device_mut().counter = 101;
        let jumped = servo.run_cycle().sample;
        assert_ne!(jumped.flags & FLAG_GLITCH, 0);
        assert_eq!(jumped.count, 101);
        assert!(servo.counters().glitches >= 1);
    }

    #[test]
    fn a_cycle_without_a_device_repeats_the_last_position_at_rest() {
        let mut servo = test_loop(LoopSettings::default(), None);
        servo.device_mut().counter = 3;
        let ok = servo.run_cycle().sample;
        servo.device_mut().fail = true;
        let failed = servo.run_cycle().sample;
        assert_eq!(failed.position, ok.position);
        assert_eq!(failed.freeze_ticks, ok.freeze_ticks);
        assert_eq!(failed.velocity, 0.0);
        assert_eq!(failed.quality.age_ticks, shm_schema::NO_AGE);
    }

    #[test]
    fn a_non_finite_estimate_is_published_as_the_count_flagged_not_finite() {
        use estimator::{Estimate, Flags};
        use shm_schema::FLAG_NOT_FINITE;
        let good = Estimate::from_count(7, Flags::NONE);
        let mut flags = 0;
        let kept = finite_or_count(good, 7, &mut flags);
        assert_eq!((kept.position, flags), (good.position, 0));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for field in 0..3 {
                let mut e = Estimate::from_count(7, Flags::NONE);
                e.position = 7.25;
                e.velocity = 100.0;
                match field {
                    0 => e.position = bad,
                    1 => e.velocity = bad,
                    _ => e.acceleration = bad,
                }
                let mut flags = 0;
                let out = finite_or_count(e, 42, &mut flags);
                assert_ne!(flags & FLAG_NOT_FINITE, 0, "field {field} = {bad}");
                assert_eq!(out.position, 42.0, "the plain count");
                assert_eq!((out.velocity, out.acceleration), (0.0, 0.0));
            }
        }
    }
}
