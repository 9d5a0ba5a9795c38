//! The simulated TUeDACS/1 MicroGiant: counters, stamp registers, freeze, DAC, ADC, faults.
//!
//! The plant side ([`MicroGiant::on_edge`], [`MicroGiant::set_time`],
//! [`MicroGiant::dac_volts`], [`MicroGiant::set_adc`]) is what the simulator drives; the host
//! side ([`MicroGiant::put_word`], [`MicroGiant::get_word`], [`MicroGiant::get_long`],
//! [`MicroGiant::set_bits_word`]) is what the vendor library offers a program.

mod channel;
mod config;
mod error;
mod faults;
mod scripted_plant;
mod tap;

pub use config::{ChannelConfig, ConfigError, DeviceConfig, StorageMode};
pub use error::DeviceError;
pub use faults::{Fault, FaultSchedule, FaultTrigger, ScheduledFault};
pub use scripted_plant::{ScriptError, ScriptedPlant};
pub use tap::{StoredTransition, TapOverflow};

use channel::Channel;
use faults::{ActiveFaults, PendingGlitch};
use tap::Tap;

use crate::plant::Edge;
use crate::register_map::{
    Half, Register, ADC_IN, ADC_MAX, ANALOG_CHANNELS, CHANNELS, DAC_FULL_SCALE_V, FROZEN_LEN,
    STAMP_MASK,
};

/// The simulated MicroGiant.
///
/// Transitions are latched on the stamp clock: a transition at true time `t` gets tick
/// `start_tick + floor(t × clock_hz × (1 + drift_ppm·1e-6))`, wrapping at 2^50 in the
/// registers. Reads of counts, stamps, counters and system time return the values latched by
/// the latest freeze (all zero before the first), so one freeze gives a consistent set however
/// many reads follow. See [`crate::register_map`] for the registers.
#[derive(Debug)]
pub struct MicroGiant {
    config: DeviceConfig,
    ticks_per_s: f64,
    now_s: f64,
    channels: [Channel; CHANNELS],
    frozen: [u32; FROZEN_LEN],
    dac: [u16; ANALOG_CHANNELS],
    adc: [u16; ANALOG_CHANNELS],
    accesses: u64,
    faults: ActiveFaults,
    tap: Tap,
    ignored_edges: u64,
}

impl MicroGiant {
    /// A device at true time zero with the given settings.
    pub fn new(config: DeviceConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let ticks_per_delay_unit = config.delay_resolution_s * config.clock_hz;
        let channels = config.channels.map(|c| Channel::new(&c, ticks_per_delay_unit));
        Ok(MicroGiant {
            ticks_per_s: config.ticks_per_s(),
            now_s: 0.0,
            channels,
            frozen: [0; FROZEN_LEN],
            dac: [0; ANALOG_CHANNELS],
            adc: [0; ANALOG_CHANNELS],
            accesses: 0,
            faults: ActiveFaults::new(&config.faults),
            tap: Tap::new(config.tap_capacity),
            ignored_edges: 0,
            config,
        })
    }

    /// The settings the device was built with (registers may have changed the modes since).
    pub fn config(&self) -> &DeviceConfig {
        &self.config
    }

    /// The unwrapped stamp tick at true time `t_s`.
    #[inline]
    pub fn tick_at(&self, t_s: f64) -> u64 {
        // The cast truncates, which is the floor for the non-negative times it sees (and
        // saturates a negative one to 0 as floor would), without a libm call per edge.
        self.config.start_tick + (t_s * self.ticks_per_s) as u64
    }

    /// The device's current true time, seconds.
    pub fn time_s(&self) -> f64 {
        self.now_s
    }

    /// Plant side: true time has reached `t_s` (timed glitches up to it fire). Time never
    /// goes back: an earlier (or NaN) `t_s` is ignored.
    pub fn set_time(&mut self, t_s: f64) {
        if t_s.is_nan() {
            return;
        }
        self.fire_timed_glitches(t_s);
        if t_s > self.now_s {
            self.now_s = t_s;
        }
    }

    /// Plant side: one encoder transition. Edges must come in time order; an edge on a channel
    /// the device does not have is counted in [`MicroGiant::ignored_edges`] and dropped.
    #[inline]
    pub fn on_edge(&mut self, edge: Edge) {
        if edge.time_s >= self.faults.next_glitch_time() {
            self.fire_timed_glitches(edge.time_s);
        }
        let tick = self.tick_at(edge.time_s);
        let ch = usize::from(edge.channel);
        let Some(channel) = self.channels.get_mut(ch) else {
            self.ignored_edges += 1;
            return;
        };
        if channel.transition(edge.count, tick) {
            self.tap.push(ch, tick, channel.count());
        }
    }

    /// Plant side: sets the counters to the plant's counts without a transition (the encoder's
    /// position at power-on).
    pub fn set_counts(&mut self, counts: [i64; CHANNELS]) {
        for (channel, count) in self.channels.iter_mut().zip(counts) {
            channel.set_plant_count(count);
        }
    }

    /// The live counter of channel `ch` (0 or 1), unwrapped, or `None` for another channel.
    pub fn counter(&self, ch: usize) -> Option<i64> {
        self.channels.get(ch).map(Channel::count)
    }

    /// Edges dropped because their channel does not exist.
    pub fn ignored_edges(&self) -> u64 {
        self.ignored_edges
    }

    /// Plant side: the voltage of DAC output `ch` (0 or 1), ±10 V full scale; an output the
    /// device does not have reads 0 V.
    pub fn dac_volts(&self, ch: usize) -> f64 {
        self.dac.get(ch).map_or(0.0, |&raw| f64::from(raw as i16) * (DAC_FULL_SCALE_V / 32768.0))
    }

    /// Plant side: the raw 12-bit value on ADC input `ch` (0 or 1). Ignored while the input is
    /// stuck by a fault.
    pub fn set_adc(&mut self, ch: usize, raw12: u16) -> Result<(), DeviceError> {
        let Some(&addr) = ADC_IN.get(ch) else {
            return Err(DeviceError::NoSuchChannel { channel: ch });
        };
        if raw12 > ADC_MAX {
            return Err(DeviceError::InvalidValue { addr, value: raw12 });
        }
        let stuck = self.faults.any(
            self.now_s,
            self.accesses,
            |f| matches!(f, Fault::StuckRegister { addr: a } if *a == addr),
        );
        if !stuck {
            self.adc[ch] = raw12;
        }
        Ok(())
    }

    /// Simulator side: moves every transition stored since the previous call (in time order,
    /// all channels) to the end of `out`. Needs [`DeviceConfig::tap_capacity`] > 0; when the
    /// tap filled up in between, the transitions that did not fit are lost and reported.
    pub fn take_stored(&mut self, out: &mut Vec<StoredTransition>) -> Result<(), TapOverflow> {
        self.tap.take(out)
    }

    /// Host register accesses so far (the numbering of access-triggered faults).
    pub fn accesses(&self) -> u64 {
        self.accesses
    }

    /// Host side: writes a 16-bit register. Writing the freeze register (any value) latches
    /// the system time and every count, stamp and counter register at once.
    pub fn put_word(&mut self, addr: u16, value: u16) -> Result<(), DeviceError> {
        self.begin_access(false)?;
        let (reg, half) = decode(addr)?;
        self.write(addr, reg, half, value)
    }

    /// Host side: sets bits `mask` in a 16-bit register (read-modify-write, one access).
    pub fn set_bits_word(&mut self, addr: u16, mask: u16) -> Result<(), DeviceError> {
        self.begin_access(false)?;
        let (reg, half) = decode(addr)?;
        let current = match reg {
            Register::Freeze => 0,
            _ => self.read(addr, reg)? as u16,
        };
        self.write(addr, reg, half, current | mask)
    }

    /// Host side: reads a 16-bit register, or one half of a 32-bit one.
    pub fn get_word(&mut self, addr: u16) -> Result<u16, DeviceError> {
        self.begin_access(true)?;
        let (reg, half) = decode(addr)?;
        let value = self.read(addr, reg)?;
        Ok(match half {
            Half::Base => value as u16,
            Half::High => (value >> 16) as u16,
        })
    }

    /// Host side: reads a 32-bit register at its base address (a 16-bit one zero-extended).
    pub fn get_long(&mut self, addr: u16) -> Result<u32, DeviceError> {
        self.begin_access(true)?;
        match decode(addr)? {
            (reg, Half::Base) => self.read(addr, reg),
            (_, Half::High) => Err(DeviceError::Misaligned { addr, base: addr - 1 }),
        }
    }

    /// Numbers the access, fires access glitches and applies transfer faults.
    fn begin_access(&mut self, is_read: bool) -> Result<(), DeviceError> {
        let n = self.accesses;
        self.accesses += 1;
        self.fire_access_glitches(n);
        let now = self.now_s;
        if self.faults.any(now, n, |f| matches!(f, Fault::Disconnect)) {
            return Err(DeviceError::Disconnected);
        }
        if is_read && self.faults.any(now, n, |f| matches!(f, Fault::ReadFailure)) {
            return Err(DeviceError::TransferFailed);
        }
        Ok(())
    }

    fn read(&self, addr: u16, reg: Register) -> Result<u32, DeviceError> {
        let frozen = |reg: Register| reg.frozen_index().map_or(0, |i| self.frozen[i]);
        Ok(match reg {
            Register::Freeze => return Err(DeviceError::WriteOnly { addr }),
            Register::TriggerMode(ch) => u32::from(self.channels[ch].mode_word()),
            Register::SkipDelay(ch) => u32::from(self.channels[ch].skip_delay()),
            Register::TsStatus(ch) => u32::from(self.channels[ch].status_word()) | frozen(reg),
            Register::DacOut(ch) => u32::from(self.dac[ch]),
            Register::AdcIn(ch) => u32::from(self.adc[ch]),
            _ => frozen(reg),
        })
    }

    fn write(
        &mut self,
        addr: u16,
        reg: Register,
        half: Half,
        value: u16,
    ) -> Result<(), DeviceError> {
        if half == Half::High {
            return Err(DeviceError::ReadOnly { addr });
        }
        match reg {
            Register::Freeze => self.freeze(),
            Register::TriggerMode(ch) => {
                if !self.channels[ch].set_mode_word(value) {
                    return Err(DeviceError::InvalidValue { addr, value });
                }
            }
            Register::SkipDelay(ch) => self.channels[ch].set_skip_delay(value),
            Register::TsStatus(ch) => self.channels[ch].set_status_word(value),
            Register::DacOut(ch) => self.dac[ch] = value,
            _ => return Err(DeviceError::ReadOnly { addr }),
        }
        Ok(())
    }

    /// Latches system time and all count, stamp and counter registers, except stuck ones.
    fn freeze(&mut self) {
        let mut next = [0u32; FROZEN_LEN];
        let tick = self.tick_at(self.now_s) & STAMP_MASK;
        next[0] = (tick >> 32) as u32;
        next[1] = tick as u32;
        for (ch, channel) in self.channels.iter_mut().enumerate() {
            let mut put = |reg: Register, value: u32| {
                if let Some(i) = reg.frozen_index() {
                    next[i] = value;
                }
            };
            put(Register::TsStatus(ch), u32::from(channel.latch_status()));
            put(Register::QdCounter(ch), channel.count() as u32);
            for (slot, s) in channel.slots().iter().enumerate() {
                let stamp = s.tick & STAMP_MASK;
                put(Register::StampCount(ch, slot), s.count as u32);
                put(Register::StampHi(ch, slot), (stamp >> 32) as u32);
                put(Register::StampLo(ch, slot), stamp as u32);
            }
        }
        self.keep_stuck(&mut next);
        self.frozen = next;
    }

    /// Restores the previous frozen value of every register stuck now.
    fn keep_stuck(&self, next: &mut [u32; FROZEN_LEN]) {
        let n = self.accesses.saturating_sub(1);
        for f in &self.faults.windows {
            let Fault::StuckRegister { addr } = f.fault else {
                continue;
            };
            if !f.when.contains(self.now_s, n) {
                continue;
            }
            if let Some(i) = Register::decode(addr).and_then(|(reg, _)| reg.frozen_index()) {
                next[i] = self.frozen[i];
            }
        }
    }

    fn fire_timed_glitches(&mut self, up_to_s: f64) {
        while let Some(&(t, glitch)) = self.faults.timed_glitches.get(self.faults.next_timed) {
            if t > up_to_s {
                break;
            }
            self.faults.next_timed += 1;
            self.glitch(glitch, t);
        }
    }

    fn fire_access_glitches(&mut self, access: u64) {
        while let Some(&(n, glitch)) = self.faults.access_glitches.get(self.faults.next_access) {
            if n > access {
                break;
            }
            self.faults.next_access += 1;
            self.glitch(glitch, self.now_s);
        }
    }

    fn glitch(&mut self, glitch: PendingGlitch, t_s: f64) {
        let tick = self.tick_at(t_s);
        let ch = glitch.channel;
        if self.channels[ch].glitch(glitch.jump, glitch.stamped, tick) {
            self.tap.push(ch, tick, self.channels[ch].count());
        }
    }
}

fn decode(addr: u16) -> Result<(Register, Half), DeviceError> {
    Register::decode(addr).ok_or(DeviceError::UnknownAddress { addr })
}
