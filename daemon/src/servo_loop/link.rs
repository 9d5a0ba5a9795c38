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
                self.dac = DacState {
                    volts,
                    cycle: answered,
                    written_ns: self.timer.now_ns(),
                };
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
        self.link = Link::Down {
            retry_at: cycle + u64::from(backoff),
            backoff,
        };
        self.counters.device_errors += 1;
        *flags |= FLAG_DEVICE_ERROR;
        send(
            &self.events,
            &mut self.counters,
            Event::DeviceError { cycle, error },
        );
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
            send(
                &self.events,
                &mut self.counters,
                Event::Reconnected { cycle },
            );
            return true;
        }
        let next = backoff.saturating_mul(2).min(self.s.reconnect_max_cycles);
        self.link = Link::Down {
            retry_at: cycle + u64::from(next),
            backoff: next,
        };
        self.counters.device_errors += 1;
        *flags |= FLAG_DEVICE_ERROR;
        send(
            &self.events,
            &mut self.counters,
            Event::ReconnectFailed {
                cycle,
                backoff_cycles: next,
            },
        );
        false
    }
}
