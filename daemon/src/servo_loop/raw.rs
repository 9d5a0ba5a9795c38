//! The raw snapshot published beside each estimate: the registers as read, with the
//! trigger mode in its wire encoding.

use estimator::TriggerMode;
use microgiant::{STATUS_ENABLE, STATUS_OVERRUN};

use super::ServoLoop;
use crate::device::Device;
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{
    EstimateSample, RawChannel, RawSnapshot, RawStampPair, DAEMON_FLAGS_MASK, TRIGGER_DELAY,
    TRIGGER_NORMAL, TRIGGER_SKIP,
};

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    pub(super) fn raw_snapshot(&self, cycle: u64, sample: &EstimateSample) -> RawSnapshot {
        let mut channels = [RawChannel::default(); 2];
        for (k, (out, ch)) in channels.iter_mut().zip(&self.snapshot.channels).enumerate() {
            let setup = &self.s.setup[k];
            let (mode, skip_delay) = match setup.mode {
                TriggerMode::Normal => (TRIGGER_NORMAL, 0),
                TriggerMode::Skip(s) => (TRIGGER_SKIP, s.min(u32::from(u16::MAX)) as u16),
                TriggerMode::Delay(_) => (TRIGGER_DELAY, setup.delay_units),
            };
            *out = RawChannel {
                count: self.raw_counts[k],
                counter_raw: ch.counter,
                status: ch.status,
                skip_delay,
                pairs: ch.pairs.map(|p| RawStampPair {
                    count: p.count,
                    _reserved: 0,
                    stamp: p.stamp,
                }),
                trigger_mode: mode,
                new_transitions: self.raw_new[k],
                lost: u8::from(ch.status & STATUS_OVERRUN != 0),
                enabled: u8::from(ch.status & STATUS_ENABLE != 0),
                _reserved: [0; 4],
            };
        }
        RawSnapshot {
            sequence: self.raw_sequence,
            cycle,
            freeze_ticks: self.raw_freeze_ticks,
            system_time_raw: self.snapshot.system_time,
            freeze_ns: sample.freeze_ns,
            channels,
            dac_volts: sample.command_volts,
            adc_raw: [self.snapshot.adc[0], self.snapshot.adc[1], 0, 0],
            flags: sample.flags & DAEMON_FLAGS_MASK,
            _reserved: 0,
        }
    }
}
