//! Faults injected on a schedule: failed transfers, disconnects, spurious counts, stuck
//! registers.

use serde::{Deserialize, Serialize};

use super::config::ConfigError;
use crate::register_map::{Half, Register, CHANNELS};

/// When a fault is active.
///
/// Time windows use true time (the simulator's time, not the drifting stamp clock). Access
/// windows count host register accesses (`put_word`, `get_word`, `get_long`,
/// `set_bits_word`, failed ones included) from 0 at construction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultTrigger {
    /// Active for `start_s <= t < start_s + duration_s`.
    Time {
        /// Start, seconds of true time.
        start_s: f64,
        /// Length, seconds.
        duration_s: f64,
    },
    /// Active for accesses numbered `first <= n < first + count`.
    Access {
        /// Number of the first affected access.
        first: u64,
        /// Number of affected accesses.
        count: u64,
    },
}

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Fault {
    /// Reads (`get_word`, `get_long`) fail with
    /// [`DeviceError::TransferFailed`](crate::DeviceError::TransferFailed); writes succeed.
    ReadFailure,
    /// Every access fails with [`DeviceError::Disconnected`](crate::DeviceError::Disconnected);
    /// after the window the device answers again with its state intact (it kept counting
    /// and stamping: externally powered, only the USB link dropped).
    Disconnect,
    /// At the start of the window the counter of `channel` jumps by `jump` counts, as a noise
    /// pulse would make it (the window's length is ignored). With `stamped`, the jump is a
    /// transition like any other (stored, subject to skip and delay, at the glitch's time);
    /// without, the counter moves but no stamp is taken. Later counts keep the offset.
    Glitch {
        /// Channel index, 0 or 1.
        channel: u8,
        /// Counts added to the counter.
        jump: i32,
        /// Whether the jump is stamped.
        stamped: bool,
    },
    /// The register at `addr` stops updating while the window lasts: freezes leave its
    /// frozen value alone (frozen registers), or `set_adc` does (ADC inputs). Any of the
    /// frozen registers or ADC inputs, at its base address.
    StuckRegister {
        /// Base address of the register.
        addr: u16,
    },
}

/// One fault with its window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduledFault {
    /// When it is active.
    pub when: FaultTrigger,
    /// What it does.
    pub fault: Fault,
}

/// The faults a device suffers, in any order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FaultSchedule {
    /// The scheduled faults.
    pub faults: Vec<ScheduledFault>,
}

impl FaultSchedule {
    /// A schedule with no faults.
    pub fn none() -> Self {
        FaultSchedule::default()
    }

    /// Adds a fault; builder style.
    pub fn with(mut self, when: FaultTrigger, fault: Fault) -> Self {
        self.faults.push(ScheduledFault { when, fault });
        self
    }

    /// Checks every window and fault.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (index, f) in self.faults.iter().enumerate() {
            let bad = |reason| Err(ConfigError::Fault { index, reason });
            if let FaultTrigger::Time { start_s, duration_s } = f.when {
                if !(start_s.is_finite() && start_s >= 0.0) {
                    return bad("start_s must be finite and not negative");
                }
                if !(duration_s.is_finite() && duration_s >= 0.0) {
                    return bad("duration_s must be finite and not negative");
                }
            }
            match f.fault {
                Fault::Glitch { channel, .. } if usize::from(channel) >= CHANNELS => {
                    return bad("glitch channel must be 0 or 1");
                }
                Fault::StuckRegister { addr } if !can_stick(addr) => {
                    return bad("stuck register must be a frozen register or an ADC input, at its base address");
                }
                _ => {}
            }
        }
        Ok(())
    }
}

fn can_stick(addr: u16) -> bool {
    match Register::decode(addr) {
        Some((reg, Half::Base)) => {
            reg.frozen_index().is_some() || matches!(reg, Register::AdcIn(_))
        }
        _ => false,
    }
}

impl FaultTrigger {
    /// Whether the window contains true time `t_s` or access number `access`.
    pub(crate) fn contains(&self, t_s: f64, access: u64) -> bool {
        match *self {
            FaultTrigger::Time { start_s, duration_s } => {
                t_s >= start_s && t_s < start_s + duration_s
            }
            FaultTrigger::Access { first, count } => access >= first && access - first < count,
        }
    }
}

/// A glitch waiting to fire.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PendingGlitch {
    pub(crate) channel: usize,
    pub(crate) jump: i32,
    pub(crate) stamped: bool,
}

/// The schedule split for cheap checks on the hot paths.
#[derive(Debug, Default)]
pub(crate) struct ActiveFaults {
    /// Faults that act on host accesses (read failures, disconnects, stuck registers).
    pub(crate) windows: Vec<ScheduledFault>,
    /// Time-triggered glitches, sorted by time, with the index of the next to fire.
    pub(crate) timed_glitches: Vec<(f64, PendingGlitch)>,
    pub(crate) next_timed: usize,
    /// Access-triggered glitches, sorted by access number, with the next to fire.
    pub(crate) access_glitches: Vec<(u64, PendingGlitch)>,
    pub(crate) next_access: usize,
}

impl ActiveFaults {
    pub(crate) fn new(schedule: &FaultSchedule) -> Self {
        let mut active = ActiveFaults::default();
        for f in &schedule.faults {
            let Fault::Glitch { channel, jump, stamped } = f.fault else {
                active.windows.push(*f);
                continue;
            };
            let glitch = PendingGlitch { channel: usize::from(channel), jump, stamped };
            match f.when {
                FaultTrigger::Time { start_s, .. } => active.timed_glitches.push((start_s, glitch)),
                FaultTrigger::Access { first, .. } => active.access_glitches.push((first, glitch)),
            }
        }
        active.timed_glitches.sort_by(|a, b| a.0.total_cmp(&b.0));
        active.access_glitches.sort_by_key(|g| g.0);
        active
    }

    /// True time of the next timed glitch, or infinity.
    #[inline]
    pub(crate) fn next_glitch_time(&self) -> f64 {
        self.timed_glitches.get(self.next_timed).map_or(f64::INFINITY, |g| g.0)
    }

    /// Whether a window fault matching `pred` is active.
    pub(crate) fn any(&self, t_s: f64, access: u64, pred: impl Fn(&Fault) -> bool) -> bool {
        self.windows.iter().any(|f| pred(&f.fault) && f.when.contains(t_s, access))
    }
}
