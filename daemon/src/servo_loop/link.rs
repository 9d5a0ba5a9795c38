//! The device link: every device call of the cycle, a failure taking the link down (0 V,
//! flagged, an event) and the reconnect with a doubling back-off.

use estimator::{PositionEstimator, RegisterDecoder};

use super::command::DacState;
use super::{send, ServoLoop};
use crate::device::{Device, DeviceError};
use crate::events::Event;
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Link {
    Up,
    Down { retry_at: u64, backoff: u32 },
}

/// The back-off after a failed reconnect that waited `backoff` cycles: doubled, at most
/// `max` cycles.
fn next_backoff(backoff: u32, max: u32) -> u32 {
    backoff.saturating_mul(2).min(max)
}

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// Whether the device link is up (reconnecting with back-off when it is down).
    pub(super) fn link_ready(&mut self, cycle: u64, flags: &mut u32) -> bool {
        if let Link::Down { retry_at, backoff } = self.link {
            if cycle < retry_at {
                *flags |= FLAG_DEVICE_ERROR;
                return false;
            }
            if !self.try_reconnect(cycle, backoff, flags) {
                return false;
            }
        }
        true
    }

    /// Writes `volts` (answering cycle `answered`) to the DAC; on failure the link goes down.
    pub(super) fn write_dac(
        &mut self,
        cycle: u64,
        volts: f64,
        answered: u64,
        flags: &mut u32,
    ) -> bool {
        match self.device.write_dac(volts) {
            Ok(()) => {
                self.dac = DacState { volts, cycle: answered, written_ns: self.timer.now_ns() };
                true
            }
            Err(error) => {
                self.device_failed(cycle, error, flags);
                false
            }
        }
    }

    /// Freezes and reads the device; on failure the link goes down.
    pub(super) fn freeze(&mut self, cycle: u64, flags: &mut u32) -> bool {
        self.freeze_ns = self.timer.now_ns();
        let result = self.device.freeze_read(&mut self.snapshot);
        if self.s.record_cycles {
            // The truth of this freeze, not of some later instant (the sim runs on).
            self.freeze_truth = self.device.truth();
        }
        match result {
            Ok(()) => true,
            Err(error) => {
                self.device_failed(cycle, error, flags);
                false
            }
        }
    }

    pub(super) fn device_failed(&mut self, cycle: u64, error: DeviceError, flags: &mut u32) {
        // Safe output first; if even that fails the reconnect path retries it.
        let _ = self.device.write_dac(0.0);
        self.dac = DacState::ZERO;
        let backoff = self.s.reconnect_initial_cycles;
        self.link = Link::Down { retry_at: cycle + u64::from(backoff), backoff };
        self.counters.device_errors += 1;
        *flags |= FLAG_DEVICE_ERROR;
        send(&self.events, &mut self.counters, Event::DeviceError { cycle, error });
    }

    pub(super) fn try_reconnect(&mut self, cycle: u64, backoff: u32, flags: &mut u32) -> bool {
        let result = self
            .device
            .reconnect()
            .and_then(|()| self.device.configure(&self.s.setup))
            .and_then(|()| self.device.write_dac(0.0));
        if result.is_ok() {
            self.link = Link::Up;
            self.dac = DacState::ZERO;
            self.decoders = [RegisterDecoder::new(); 2];
            self.estimator.reset();
            if let Some(m) = &mut self.model {
                m.operating.reset();
            }
            if let Some(a) = &mut self.analog {
                a.reset();
            }
            self.last_count = None;
            self.last_freeze_ticks = None;
            self.newest_stamp_count = None;
            self.counters.reconnects += 1;
            *flags |= FLAG_DEVICE_RECONNECTED;
            send(&self.events, &mut self.counters, Event::Reconnected { cycle });
            return true;
        }
        let next = next_backoff(backoff, self.s.reconnect_max_cycles);
        self.link = Link::Down { retry_at: cycle + u64::from(next), backoff: next };
        self.counters.device_errors += 1;
        *flags |= FLAG_DEVICE_ERROR;
        send(
            &self.events,
            &mut self.counters,
            Event::ReconnectFailed { cycle, backoff_cycles: next },
        );
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo_loop::fake::test_loop;
    use crate::servo_loop::LoopSettings;

    #[test]
    fn the_back_off_doubles_up_to_its_limit() {
        assert_eq!(next_backoff(1, 1000), 2);
        assert_eq!(next_backoff(600, 1000), 1000);
        assert_eq!(next_backoff(u32::MAX, u32::MAX), u32::MAX);
    }

    #[test]
    fn a_failed_device_is_retried_after_a_doubling_back_off() {
        let s = LoopSettings {
            reconnect_initial_cycles: 2,
            reconnect_max_cycles: 4,
            ..LoopSettings::default()
        };
        let mut servo = test_loop(s, None);
        servo.device_mut().fail = true;
        // Cycle 0 fails (retry at 2), cycle 2's retry fails (retry at 2 + 4 = 6).
        for cycle in 0..6 {
            let out = servo.run_cycle();
            assert!(!out.device_ok, "{cycle}");
            assert_ne!(out.sample.flags & FLAG_DEVICE_ERROR, 0, "{cycle}");
            assert_eq!(out.sample.command_volts, 0.0);
        }
        assert_eq!(servo.device().reconnects, 1);
        assert_eq!(servo.counters().device_errors, 2);
        servo.device_mut().fail = false;
        let out = servo.run_cycle();
        assert!(out.device_ok);
        assert_ne!(out.sample.flags & FLAG_DEVICE_RECONNECTED, 0);
        assert_eq!(servo.device().reconnects, 2);
        assert_eq!(servo.counters().reconnects, 1);
        // Only the cycle with a device published a raw snapshot.
        assert_eq!(servo.publisher().raws().count(), 1);
    }
}
