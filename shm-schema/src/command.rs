//! What a controller sends back.

use core::mem::{align_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// A controller's command, published on [`Service::Command`](crate::Service::Command). The
/// daemon applies the newest one at the start of the next cycle.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("stampd::Command::v1")]
pub struct Command {
    /// The controller's own count of commands, from 0.
    pub sequence: u64,
    /// The [`cycle`](crate::EstimateSample::cycle) of the estimate this command answers:
    /// the daemon reports it back in
    /// [`command_cycle`](crate::EstimateSample::command_cycle), for round-trip measurements.
    pub cycle_answered: u64,
    /// Requested DAC voltage, V (the daemon clamps it to its output limit).
    pub volts: f64,
    /// [`COMMAND_ENABLE`](crate::COMMAND_ENABLE), [`COMMAND_ZERO`](crate::COMMAND_ZERO).
    pub flags: u32,
    /// Zero.
    pub _reserved: u32,
}

const _: () = assert!(size_of::<Command>() == 32);
const _: () = assert!(align_of::<Command>() == 8);
