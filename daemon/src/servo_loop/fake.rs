//! A device for the unit tests: registers held in memory, failures on request.

use super::{LoopSettings, ServoLoop};
use crate::device::{ChannelSetup, Device, DeviceError, Link, Snapshot};
use crate::publisher::{MemoryPublisher, Responder};
use crate::timer::VirtualTimer;

/// Every call fails while `fail` is set; each freeze advances the system time by `step`
/// ticks and latches `counter` on channel 1.
#[derive(Debug)]
pub(super) struct FakeDevice {
    pub(super) fail: bool,
    pub(super) time: u64,
    pub(super) step: u64,
    pub(super) counter: u32,
    pub(super) dac: f64,
    pub(super) reconnects: u32,
}

impl Default for FakeDevice {
    fn default() -> Self {
        // One millisecond of the 20 MHz stamp clock per freeze: the 1 kHz default loop.
        FakeDevice { fail: false, time: 0, step: 20_000, counter: 0, dac: 0.0, reconnects: 0 }
    }
}

impl FakeDevice {
    fn check(&self) -> Result<(), DeviceError> {
        if self.fail {
            Err(DeviceError::Transfer)
        } else {
            Ok(())
        }
    }
}

impl Device for FakeDevice {
    fn name(&self) -> &'static str {
        "fake"
    }
    fn configure(&mut self, _setup: &[ChannelSetup; 2]) -> Result<(), DeviceError> {
        self.check()
    }
    fn write_dac(&mut self, volts: f64) -> Result<(), DeviceError> {
        self.check()?;
        self.dac = volts;
        Ok(())
    }
    fn read_dac(&mut self) -> Result<f64, DeviceError> {
        self.check()?;
        Ok(self.dac)
    }
    fn freeze_read(&mut self, out: &mut Snapshot) -> Result<(), DeviceError> {
        self.check()?;
        self.time += self.step;
        out.system_time = self.time;
        out.channels[0].counter = self.counter;
        Ok(())
    }
}

impl Link for FakeDevice {
    fn reconnect(&mut self) -> Result<(), DeviceError> {
        self.reconnects += 1;
        self.check()
    }
}

/// The loop under test: the fake device, an in-memory publisher (with `responder` as its
/// controller), virtual time.
pub(super) type TestLoop = ServoLoop<FakeDevice, MemoryPublisher, VirtualTimer>;

/// A loop with settings `s` over a working fake device.
pub(super) fn test_loop(s: LoopSettings, responder: Option<Responder>) -> TestLoop {
    let mut publisher = MemoryPublisher::new(64);
    if let Some(r) = responder {
        publisher = publisher.with_responder(r);
    }
    match ServoLoop::new(s, FakeDevice::default(), publisher, VirtualTimer::new()) {
        Ok(l) => l,
        Err(e) => panic!("the fake device refused the loop: {e}"),
    }
}
