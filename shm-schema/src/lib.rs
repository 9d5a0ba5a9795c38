//! # shm-schema
//!
//! The plain data that the stampd daemon shares over [iceoryx2] shared memory, and the names
//! of the services it lives on. Every type is `#[repr(C)]`, `Copy`, [`ZeroCopySend`] with an
//! explicit versioned type name (`stampd::EstimateSample::v3`, ...), and its size, alignment
//! and padding are fixed at compile time: no implicit padding, every hole is a `_reserved`
//! field that is written as zero. iceoryx2 compares type name, size and alignment when a
//! client opens a service, so a client built against another version of a type is refused
//! instead of misreading it. A changed layout gets a new `::vN` name.
//!
//! | service (`<prefix>/…`) | pattern | payload | who publishes |
//! |---|---|---|---|
//! | `ctl-estimate` | publish-subscribe | [`EstimateSample`] | the daemon's servo loop, every cycle, for the controller and the loggers (and the daemon's relay) |
//! | `estimate` | publish-subscribe | [`EstimateSample`] | the daemon's relay, every estimate of `ctl-estimate` unchanged, for every other client |
//! | `raw` | publish-subscribe | [`RawSnapshot`] | the daemon, every cycle |
//! | `stats` | publish-subscribe | [`Stats`] | the daemon, every N cycles |
//! | `command` | publish-subscribe | [`Command`] | one controller at a time |
//! | `estimate-event` | event | [`EVENT_NEW_ESTIMATE`] | the daemon, after each estimate, for every client but the controller |
//! | `ctl-event` | event | [`EVENT_NEW_ESTIMATE`] | the daemon, after each estimate, for the controller |
//! | `units` | publish-subscribe (history 1) | [`Units`] | the daemon, once at start |
//!
//! [`service_name`] builds the names; the prefix is `stampd/<device>`, [`DEFAULT_PREFIX`]
//! for the simulated device. The quality-of-service settings (buffer sizes, overflow) belong
//! to the daemon's IPC layer, not to this crate.
//!
//! C and C++ controllers use `include/stampd.h`, which declares the same structs and the
//! client C API that `client-lib` implements. [`layouts`] describes every type as data (names,
//! size, alignment, each field's offset and size): this crate's tests check the header
//! against it field by field, and the system tests check the Python module's ctypes copies.
//!
//! ## Flags
//! [`EstimateSample::flags`] carries the estimator's quality bits (`estimator::Flags`, bits
//! 0..=15, copied here as `FLAG_NO_STAMPS` ... `FLAG_NO_VELOCITY`) and the daemon's bits
//! (16..=31: `FLAG_DEADLINE_MISSED`, `FLAG_WATCHDOG_TRIPPED`, ...). [`FLAG_NAMES`] names them.
//!
//! ## Permissions
//! iceoryx2 creates the shared memory, event and node files of services and ports
//! owner-only (mode 0600): a client running as another user cannot open the daemon's
//! services. The daemon and all its clients therefore run as one service user (the systemd
//! unit's dedicated user, with `RemoveIPC=no` so systemd does not delete the segments); a
//! developer running the demo runs everything as themselves. (iceoryx2 also keeps one
//! 16-byte global management segment in `/dev/shm`, shared by all its users; it holds no
//! data of ours. Its `dev_permissions` feature, which opens everything up, is not used.)
//!
//! ## Example
//! ```
//! use shm_schema::{
//!     service_name, Command, EstimateSample, Service, COMMAND_ENABLE, DEFAULT_PREFIX,
//!     FLAG_NO_CONTROLLER, NO_CYCLE,
//! };
//!
//! assert_eq!(service_name(DEFAULT_PREFIX, Service::Estimate), "stampd/sim0/estimate");
//!
//! let sample = EstimateSample {
//!     cycle: 41,
//!     position: 12.25,
//!     flags: FLAG_NO_CONTROLLER,
//!     command_cycle: NO_CYCLE,
//!     ..EstimateSample::default()
//! };
//! assert!(sample.has(FLAG_NO_CONTROLLER));
//!
//! // A controller answers the estimate of cycle 41.
//! let command = Command {
//!     sequence: 0,
//!     cycle_answered: sample.cycle,
//!     volts: -0.5,
//!     flags: COMMAND_ENABLE,
//!     _reserved: 0,
//! };
//! assert_eq!(core::mem::size_of_val(&command), 32);
//! ```
//!
//! [iceoryx2]: https://docs.rs/iceoryx2/0.10.0

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod analog_flags;
mod command;
mod estimate_sample;
mod flags;
mod layout;
mod raw_snapshot;
mod service;
mod stats;
mod units;

pub use analog_flags::{
    ANALOG_BAD_RADIUS, ANALOG_DEAD_CHANNEL, ANALOG_DISAGREES_WITH_COUNT, ANALOG_FLAG_NAMES,
    ANALOG_INVALID, ANALOG_SATURATED, ANALOG_UNCALIBRATED, ANALOG_ZERO_RADIUS,
};
pub use command::Command;
pub use estimate_sample::{EstimateSample, SampleQuality, NO_AGE, NO_CYCLE};
pub use flags::{
    COMMAND_ENABLE, COMMAND_ZERO, DAEMON_FLAGS_MASK, ESTIMATOR_FLAGS_MASK, FLAG_CLAMPED,
    FLAG_CORRECTION_CLAMPED, FLAG_DEADLINE_MISSED, FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED,
    FLAG_DIRECTION_GUESSED, FLAG_GLITCH, FLAG_LOST_STAMPS, FLAG_LOST_TRANSITIONS, FLAG_NAMES,
    FLAG_NOT_FINITE, FLAG_NO_CONTROLLER, FLAG_NO_STAMPS, FLAG_NO_VELOCITY, FLAG_OUTPUT_CLAMPED,
    FLAG_PREDICTED, FLAG_REDUCED_ORDER, FLAG_RT_NOT_OBTAINED, FLAG_STOPPING, FLAG_TIME_STUCK,
    FLAG_VELOCITY_BOUNDED, FLAG_WATCHDOG_TRIPPED,
};
pub use iceoryx2::prelude::ZeroCopySend;
pub use layout::{layouts, FieldLayout, TypeLayout};
pub use raw_snapshot::{
    RawChannel, RawSnapshot, RawStampPair, ADC_INPUTS, RAW_CHANNELS, STAMP_REGISTERS,
    TRIGGER_DELAY, TRIGGER_NORMAL, TRIGGER_SKIP,
};
pub use service::{service_name, Service, DEFAULT_PREFIX, EVENT_NEW_ESTIMATE};
pub use stats::{
    latency_bucket, latency_bucket_lower_ns, Stats, LATENCY_BUCKETS, RECORD_ACTIVE, RECORD_OFF,
    RECORD_STOPPED,
};
pub use units::{InvalidUnitsName, Units, UNITS_NAME_LEN};
