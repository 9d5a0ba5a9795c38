//! A [`Device`] over any register bus: the one implementation of freeze-and-read.

use estimator::{RawPair, REGISTER_DEPTH};
use microgiant::{ADC_MAX, DAC_FULL_SCALE_V, STATUS_ENABLE};

use super::{ChannelSetup, Device, DeviceError, Link, RegisterMap, Snapshot};

/// Register-level access to the device, as the vendor library offers it (its connection
/// and clock: [`Link`]).
pub trait RegisterBus: Link {
    /// Writes a 16-bit register.
    fn put_word(&mut self, addr: u16, value: u16) -> Result<(), DeviceError>;
    /// ORs `mask` into a 16-bit register.
    fn set_bits_word(&mut self, addr: u16, mask: u16) -> Result<(), DeviceError>;
    /// Reads a 32-bit register (a 16-bit one zero-extended).
    fn get_long(&mut self, addr: u16) -> Result<u32, DeviceError>;
}

/// A [`Device`] reading the registers of `map` over the bus `B`.
#[derive(Debug)]
pub struct RegisterDevice<B> {
    bus: B,
    map: RegisterMap,
    name: &'static str,
    read_adc: bool,
}

impl<B: RegisterBus> RegisterDevice<B> {
    /// A device called `name` on `bus` with register map `map`.
    pub fn new(bus: B, map: RegisterMap, name: &'static str) -> Self {
        RegisterDevice { bus, map, name, read_adc: false }
    }

    /// The bus.
    pub fn bus(&self) -> &B {
        &self.bus
    }

    /// The bus, mutably.
    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    fn read_stamp(&mut self, first: u16, hi: u16, lo: u16) -> Result<RawPair, DeviceError> {
        let count = self.bus.get_long(first)?;
        let hi = u64::from(self.bus.get_long(first + hi)?);
        let lo = u64::from(self.bus.get_long(first + lo)?);
        Ok(RawPair { count, stamp: (hi << 32) | lo })
    }
}

/// Volts to the DAC's two's-complement word, ±10 V full scale.
pub(crate) fn volts_to_word(volts: f64) -> u16 {
    let raw = (volts / DAC_FULL_SCALE_V * 32768.0).round();
    let raw = if raw.is_nan() { 0.0 } else { raw };
    raw.clamp(-32768.0, 32767.0) as i16 as u16
}

impl<B: RegisterBus> Device for RegisterDevice<B> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn configure(&mut self, setup: &[ChannelSetup; 2]) -> Result<(), DeviceError> {
        for (ch, s) in setup.iter().enumerate() {
            let regs = self.map.channels[ch];
            let (mode, count) = s.storage();
            self.bus.put_word(regs.trigger_mode, mode.register())?;
            self.bus.put_word(regs.skip_delay, count)?;
            self.bus.set_bits_word(regs.status, STATUS_ENABLE)?;
        }
        Ok(())
    }

    fn write_dac(&mut self, volts: f64) -> Result<(), DeviceError> {
        self.bus.put_word(self.map.dac, volts_to_word(volts))
    }

    fn read_dac(&mut self) -> Result<f64, DeviceError> {
        let raw = self.bus.get_long(self.map.dac)? as u16 as i16;
        Ok(f64::from(raw) * DAC_FULL_SCALE_V / 32768.0)
    }

    fn freeze_read(&mut self, out: &mut Snapshot) -> Result<(), DeviceError> {
        self.bus.put_word(self.map.freeze, 1)?;
        let hi = u64::from(self.bus.get_long(self.map.system_time_hi)?);
        let lo = u64::from(self.bus.get_long(self.map.system_time_lo)?);
        out.system_time = (hi << 32) | lo;
        for ch in 0..2 {
            let regs = self.map.channels[ch];
            out.channels[ch].status = self.bus.get_long(regs.status)? as u16;
            out.channels[ch].counter = self.bus.get_long(regs.counter)?;
            for slot in 0..REGISTER_DEPTH {
                let first = regs.first_stamp + regs.stride * slot as u16;
                out.channels[ch].pairs[slot] =
                    self.read_stamp(first, regs.stamp_hi_offset, regs.stamp_lo_offset)?;
            }
        }
        if self.read_adc {
            for (v, addr) in out.adc.iter_mut().zip(self.map.adc) {
                *v = (self.bus.get_long(addr)? & u32::from(ADC_MAX)) as u16;
            }
        }
        Ok(())
    }

    fn set_read_adc(&mut self, on: bool) {
        self.read_adc = on;
    }
}

impl<B: RegisterBus> Link for RegisterDevice<B> {
    fn reconnect(&mut self) -> Result<(), DeviceError> {
        // A probe read first: a transfer error may have passed without re-opening (which
        // would reset a real device's session).
        if self.bus.get_long(self.map.dac).is_ok() {
            return Ok(());
        }
        self.bus.reconnect()?;
        self.bus.get_long(self.map.dac).map(|_| ())
    }

    fn set_virtual_time(&mut self, t_ns: u64) {
        self.bus.set_virtual_time(t_ns);
    }

    fn is_virtual(&self) -> bool {
        self.bus.is_virtual()
    }

    fn truth(&self) -> Option<[f64; 2]> {
        self.bus.truth()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dac_words_are_twos_complement_full_scale() {
        assert_eq!(volts_to_word(0.0), 0);
        assert_eq!(volts_to_word(5.0), 16384);
        assert_eq!(volts_to_word(-10.0), 0x8000);
        assert_eq!(volts_to_word(20.0), 0x7FFF);
        assert_eq!(volts_to_word(f64::NAN), 0);
    }
}
