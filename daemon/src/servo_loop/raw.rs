//! The raw snapshot published beside each estimate: the registers as read, with the
//! trigger mode in its wire encoding.

use microgiant::{StorageMode, STATUS_ENABLE, STATUS_OVERRUN};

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
            let (mode, skip_delay) = self.s.setup[k].storage();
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
                trigger_mode: wire_mode(mode),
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

/// A storage mode in the raw snapshot's encoding, `TRIGGER_*` (the register's numbers,
/// checked at compile time in the crate root).
fn wire_mode(mode: StorageMode) -> u8 {
    match mode {
        StorageMode::Normal => TRIGGER_NORMAL,
        StorageMode::Skip => TRIGGER_SKIP,
        StorageMode::Delay => TRIGGER_DELAY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo_loop::fake::test_loop;
    use crate::servo_loop::LoopSettings;

    #[test]
    fn each_storage_mode_has_its_wire_encoding() {
        assert_eq!(wire_mode(StorageMode::Normal), TRIGGER_NORMAL);
        assert_eq!(wire_mode(StorageMode::Skip), TRIGGER_SKIP);
        assert_eq!(wire_mode(StorageMode::Delay), TRIGGER_DELAY);
    }

    #[test]
    fn the_raw_snapshot_carries_the_registers_of_its_cycle() {
        let mut servo = test_loop(LoopSettings::default(), None);
        servo.device_mut().counter = 7;
        let sample = servo.run_cycle().sample;
        let raw = *servo.publisher().raws().last().expect("a raw snapshot");
        assert_eq!((raw.sequence, raw.cycle), (0, 0));
        assert_eq!(raw.system_time_raw, 20_000);
        assert_eq!(raw.freeze_ticks, sample.freeze_ticks);
        assert_eq!(raw.channels[0].counter_raw, 7);
        assert_eq!(raw.channels[0].count, sample.count);
        assert_eq!(raw.channels[0].trigger_mode, TRIGGER_NORMAL);
    }
}
