//! The device and the world together, driven by a clock.

use crate::clock::{Clock, VirtualClock};
use crate::device::{DeviceError, MicroGiant};
use crate::plant::Plant;
use crate::register_map as reg;

/// A [`MicroGiant`] wired to a [`Plant`]: DAC output 1 drives the plant, the plant's encoder
/// transitions feed the device's counters and stamp registers.
///
/// Drive it explicitly with [`Simulator::advance_to`] / [`Simulator::step`], or through the
/// register accessors, which first bring the world up to the clock's "now" (with a
/// [`MonotonicClock`](crate::MonotonicClock) that makes the device run in real time).
#[derive(Debug)]
pub struct Simulator<P: Plant, C: Clock = VirtualClock> {
    device: MicroGiant,
    plant: P,
    clock: C,
    truth_at_freeze: [f64; 2],
}

impl<P: Plant, C: Clock> Simulator<P, C> {
    /// Wires `device` to `plant`; the device's counters start at the plant's counts and its
    /// time at the plant's time.
    pub fn new(mut device: MicroGiant, plant: P, clock: C) -> Self {
        device.set_counts(plant.counts());
        device.set_time(plant.time_s());
        let truth_at_freeze = plant.truth_counts();
        Simulator { device, plant, clock, truth_at_freeze }
    }

    /// True time of the world, seconds.
    pub fn time_s(&self) -> f64 {
        self.plant.time_s()
    }

    /// Advances the world to true time `t_s` with the DAC held at its current value, feeding
    /// every transition to the device. A time not after the current one does nothing.
    pub fn advance_to(&mut self, t_s: f64) {
        if t_s.is_nan() || t_s <= self.plant.time_s() {
            return;
        }
        let device = &mut self.device;
        let dac_volts = device.dac_volts(0);
        self.plant.advance(t_s, dac_volts, &mut |edge| device.on_edge(edge));
        self.device.set_time(t_s);
    }

    /// Advances the world by `dt_s` seconds.
    pub fn step(&mut self, dt_s: f64) {
        self.advance_to(self.plant.time_s() + dt_s);
    }

    /// Brings the world up to the clock's "now" (nothing when the world is already there).
    pub fn sync(&mut self) {
        self.advance_to(self.clock.now_s());
    }

    /// The device.
    pub fn device(&self) -> &MicroGiant {
        &self.device
    }

    /// The device, mutably (plant-side inputs such as ADC values, the stored-transition tap).
    pub fn device_mut(&mut self) -> &mut MicroGiant {
        &mut self.device
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant's true angles (in each channel's counts) at the latest freeze: what the
    /// frozen registers measured, not where the plant went while they were read.
    pub fn truth_at_freeze(&self) -> [f64; 2] {
        self.truth_at_freeze
    }

    /// The plant, mutably.
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The clock.
    pub fn clock(&self) -> &C {
        &self.clock
    }

    /// The clock, mutably (to advance a [`VirtualClock`]).
    pub fn clock_mut(&mut self) -> &mut C {
        &mut self.clock
    }

    /// [`MicroGiant::put_word`] at the clock's "now". A write to the freeze register first
    /// samples the plant's ADC inputs ([`Plant::sample_adc`]), so both ADCs hold the values at
    /// the freeze.
    pub fn put_word(&mut self, addr: u16, value: u16) -> Result<(), DeviceError> {
        self.sync();
        self.sample_adc_at(addr)?;
        self.device.put_word(addr, value)
    }

    /// [`MicroGiant::set_bits_word`] at the clock's "now" (sampling the ADCs on a freeze, as
    /// [`Simulator::put_word`]).
    pub fn set_bits_word(&mut self, addr: u16, mask: u16) -> Result<(), DeviceError> {
        self.sync();
        self.sample_adc_at(addr)?;
        self.device.set_bits_word(addr, mask)
    }

    fn sample_adc_at(&mut self, addr: u16) -> Result<(), DeviceError> {
        if addr == reg::FREEZE {
            self.truth_at_freeze = self.plant.truth_counts();
            if let Some(raw) = self.plant.sample_adc() {
                for (ch, v) in raw.into_iter().enumerate() {
                    self.device.set_adc(ch, v)?;
                }
            }
        }
        Ok(())
    }

    /// [`MicroGiant::get_word`] at the clock's "now".
    pub fn get_word(&mut self, addr: u16) -> Result<u16, DeviceError> {
        self.sync();
        self.device.get_word(addr)
    }

    /// [`MicroGiant::get_long`] at the clock's "now".
    pub fn get_long(&mut self, addr: u16) -> Result<u32, DeviceError> {
        self.sync();
        self.device.get_long(addr)
    }
}
