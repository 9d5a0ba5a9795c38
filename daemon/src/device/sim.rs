//! The simulated backends: hw-sim's [`Simulator`] in the process, on the monotonic clock
//! (`sim`) or on a virtual clock the loop advances (`virtual`).

use hw_sim::{Clock, MicroGiant, MonotonicClock, Plant, Simulator, VirtualClock};

use super::{DeviceError, Link, RegisterBus, RegisterDevice, RegisterMap};

/// The plant behind a simulated device, chosen at run time (a scenario's world, or a
/// scripted plant); hw-sim implements `Plant` for boxes.
pub type BoxedPlant = Box<dyn Plant + Send>;

/// hw-sim's simulator as a register bus.
pub struct SimBus<P: Plant, C: Clock> {
    sim: Simulator<P, C>,
    virtual_clock: bool,
}

impl<P: Plant, C: Clock> std::fmt::Debug for SimBus<P, C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimBus")
            .field("time_s", &self.sim.time_s())
            .field("virtual_clock", &self.virtual_clock)
            .finish()
    }
}

/// The `sim` backend: the simulator on the host's monotonic clock.
pub type SimDevice = RegisterDevice<SimBus<BoxedPlant, MonotonicClock>>;
/// The `virtual` backend: the simulator on a virtual clock set by the loop.
pub type VirtualDevice = RegisterDevice<SimBus<BoxedPlant, VirtualClock>>;

impl<P: Plant, C: Clock> SimBus<P, C> {
    /// The simulator.
    pub fn simulator(&self) -> &Simulator<P, C> {
        &self.sim
    }

    /// The simulator, mutably.
    pub fn simulator_mut(&mut self) -> &mut Simulator<P, C> {
        &mut self.sim
    }
}

impl SimDevice {
    /// A `sim` device: `device` wired to `plant`, in real time from now.
    pub fn sim(device: MicroGiant, plant: Box<dyn Plant + Send>) -> Self {
        let sim = Simulator::new(device, plant, MonotonicClock::new());
        let bus = SimBus { sim, virtual_clock: false };
        RegisterDevice::new(bus, RegisterMap::default(), "sim")
    }
}

impl VirtualDevice {
    /// A `virtual` device: `device` wired to `plant`, at virtual time zero.
    pub fn virtual_clock(device: MicroGiant, plant: Box<dyn Plant + Send>) -> Self {
        let sim = Simulator::new(device, plant, VirtualClock::new());
        let bus = SimBus { sim, virtual_clock: true };
        RegisterDevice::new(bus, RegisterMap::default(), "virtual")
    }
}

impl<P: Plant + Send, C: Clock + Send + VirtualTime> RegisterBus for SimBus<P, C> {
    fn put_word(&mut self, addr: u16, value: u16) -> Result<(), DeviceError> {
        Ok(self.sim.put_word(addr, value)?)
    }
    fn set_bits_word(&mut self, addr: u16, mask: u16) -> Result<(), DeviceError> {
        Ok(self.sim.set_bits_word(addr, mask)?)
    }
    fn get_long(&mut self, addr: u16) -> Result<u32, DeviceError> {
        Ok(self.sim.get_long(addr)?)
    }
}

impl<P: Plant + Send, C: Clock + Send + VirtualTime> Link for SimBus<P, C> {
    fn reconnect(&mut self) -> Result<(), DeviceError> {
        // The simulated link needs no re-open: the probe read tells whether it is back.
        Ok(())
    }
    fn set_virtual_time(&mut self, t_ns: u64) {
        C::set(self.sim.clock_mut(), t_ns as f64 * 1e-9);
    }
    fn is_virtual(&self) -> bool {
        self.virtual_clock
    }
    fn truth(&self) -> Option<[f64; 2]> {
        Some(self.sim.truth_at_freeze())
    }
}

/// Clocks the loop can set (only the virtual one moves).
pub trait VirtualTime {
    /// Sets the clock to `t_s` (ignored by real-time clocks).
    fn set(&mut self, t_s: f64);
}

impl VirtualTime for VirtualClock {
    fn set(&mut self, t_s: f64) {
        VirtualClock::set(self, t_s);
    }
}

impl VirtualTime for MonotonicClock {
    fn set(&mut self, _t_s: f64) {}
}

/// The simulator's register errors as the daemon's device errors.
impl From<hw_sim::DeviceError> for DeviceError {
    fn from(e: hw_sim::DeviceError) -> Self {
        use hw_sim::DeviceError as E;
        match e {
            E::TransferFailed => DeviceError::Transfer,
            E::Disconnected => DeviceError::Disconnected,
            E::UnknownAddress { addr }
            | E::Misaligned { addr, .. }
            | E::ReadOnly { addr }
            | E::WriteOnly { addr }
            | E::InvalidValue { addr, .. } => DeviceError::Register { addr },
            E::NoSuchChannel { .. } => DeviceError::Register { addr: 0 },
        }
    }
}
