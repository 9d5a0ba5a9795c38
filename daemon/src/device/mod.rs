//! The data-acquisition device behind one trait, and its backends.
//!
//! Every backend talks registers ([`RegisterBus`]); [`RegisterDevice`] turns a bus and a
//! [`RegisterMap`] into a [`Device`]: freeze, read the snapshot, write the DAC, configure
//! the trigger mode.

mod error;
mod link;
mod register_device;
mod register_map;
mod sim;
mod sim_error;
mod sim_setup;
mod snapshot;
mod vendor;

pub use error::DeviceError;
pub use link::Link;
pub use register_device::{RegisterBus, RegisterDevice};
pub use register_map::{ChannelRegisters, RegisterMap};
pub use sim::{BoxedPlant, SimBus, SimDevice, VirtualDevice, VirtualTime};
pub use sim_error::SimSetupError;
pub use sim_setup::{SimRecipe, MAX_TAP_CAPACITY};
pub use snapshot::{ChannelSetup, ChannelSnapshot, Snapshot};
pub use vendor::{VendorBus, VendorDevice, VendorLoadError, VendorSymbols};

/// A MicroGiant-like device as the servo loop uses it (its connection and clock: [`Link`]).
///
/// Calls are short and allocate nothing; errors are small `Copy` values.
pub trait Device: Link {
    /// A short name for logs (`"sim"`, `"virtual"`, `"vendor"`).
    fn name(&self) -> &'static str;
    /// Sets each channel's trigger mode and enables time stamping.
    fn configure(&mut self, setup: &[ChannelSetup; 2]) -> Result<(), DeviceError>;
    /// Sets DAC output 1, volts (clamped to the converter's range).
    fn write_dac(&mut self, volts: f64) -> Result<(), DeviceError>;
    /// Reads DAC output 1 back, volts.
    fn read_dac(&mut self) -> Result<f64, DeviceError>;
    /// Freezes the device and reads system time and both channels into `out` (and ADC
    /// inputs 1 and 2, after [`Device::set_read_adc`]).
    fn freeze_read(&mut self, out: &mut Snapshot) -> Result<(), DeviceError>;
    /// Whether [`Device::freeze_read`] also reads ADC inputs 1 and 2 (the analog encoder).
    /// Devices without ADC inputs ignore it; their snapshot's `adc` stays 0, which the
    /// analog interpolator flags as signals at the centre.
    fn set_read_adc(&mut self, _on: bool) {}
}

impl<D: Device + ?Sized> Device for Box<D> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn configure(&mut self, setup: &[ChannelSetup; 2]) -> Result<(), DeviceError> {
        (**self).configure(setup)
    }
    fn write_dac(&mut self, volts: f64) -> Result<(), DeviceError> {
        (**self).write_dac(volts)
    }
    fn read_dac(&mut self) -> Result<f64, DeviceError> {
        (**self).read_dac()
    }
    fn freeze_read(&mut self, out: &mut Snapshot) -> Result<(), DeviceError> {
        (**self).freeze_read(out)
    }
    fn set_read_adc(&mut self, on: bool) {
        (**self).set_read_adc(on)
    }
}

impl<D: Link + ?Sized> Link for Box<D> {
    fn reconnect(&mut self) -> Result<(), DeviceError> {
        (**self).reconnect()
    }
    fn set_virtual_time(&mut self, t_ns: u64) {
        (**self).set_virtual_time(t_ns)
    }
    fn is_virtual(&self) -> bool {
        (**self).is_virtual()
    }
    fn truth(&self) -> Option<[f64; 2]> {
        (**self).truth()
    }
}
