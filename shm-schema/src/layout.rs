//! The layout of every shared-memory type as data: what the C header (`stampd.h`) and the
//! Python module (`stampd.py`) must both match, so each of their tests checks against this
//! one description instead of listing the fields again.

use core::mem::{align_of, offset_of, size_of};

use crate::{
    Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality, Stats, Units,
    ZeroCopySend,
};

/// One field of a shared-memory type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldLayout {
    /// The field's name, the same in Rust, C and Python.
    pub name: &'static str,
    /// Its offset in the type, bytes.
    pub offset: usize,
    /// Its size, bytes.
    pub size: usize,
}

/// One shared-memory type: its names, size, alignment and every field in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TypeLayout {
    /// The Rust type's name (`EstimateSample`); the Python class has the same.
    pub name: &'static str,
    /// The C typedef in `stampd.h` (`stampd_estimate_sample_t`).
    pub c_name: &'static str,
    /// The name iceoryx2 matches services by ([`ZeroCopySend::type_name`]).
    pub type_name: &'static str,
    /// `size_of`, bytes.
    pub size: usize,
    /// `align_of`, bytes.
    pub align: usize,
    /// Every field, in declaration order; together they cover every byte (the types have no
    /// implicit padding: the reserved bytes are named fields).
    pub fields: Vec<FieldLayout>,
}

/// Size of the field a projection points at.
fn field_size<T, F>(_: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

fn type_name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: `type_name` is unsafe because iceoryx2 trusts it to name the layout; here it
    // is only read, to be compared with the clients' copies.
    unsafe { <T as ZeroCopySend>::type_name() }
}

macro_rules! layout {
    ($rust:ident, $c:literal, [$($field:ident),* $(,)?]) => {
        TypeLayout {
            name: stringify!($rust),
            c_name: $c,
            type_name: type_name::<$rust>(),
            size: size_of::<$rust>(),
            align: align_of::<$rust>(),
            fields: vec![$(FieldLayout {
                name: stringify!($field),
                offset: offset_of!($rust, $field),
                size: field_size(|s: &$rust| &s.$field),
            }),*],
        }
    };
}

/// The layout of every type in shared memory, nested types first.
pub fn layouts() -> Vec<TypeLayout> {
    vec![
        layout!(
            SampleQuality,
            "stampd_sample_quality_t",
            [residual, age_ticks, stamps_used, order, _reserved]
        ),
        layout!(
            EstimateSample,
            "stampd_estimate_sample_t",
            [
                sequence,
                cycle,
                freeze_ticks,
                freeze_ns,
                publish_ns,
                position,
                velocity,
                acceleration,
                count,
                reference_count,
                quality,
                flags,
                reference_valid,
                _reserved,
                wake_latency_ns,
                command_volts,
                command_cycle,
                analog_position,
                analog_rough,
                analog_flags,
                analog_enabled,
                _reserved_analog,
                command_ns,
                command_deadline_ns,
            ]
        ),
        layout!(RawStampPair, "stampd_raw_stamp_pair_t", [count, _reserved, stamp]),
        layout!(
            RawChannel,
            "stampd_raw_channel_t",
            [
                count,
                counter_raw,
                status,
                skip_delay,
                pairs,
                trigger_mode,
                new_transitions,
                lost,
                enabled,
                _reserved,
            ]
        ),
        layout!(
            RawSnapshot,
            "stampd_raw_snapshot_t",
            [
                sequence,
                cycle,
                freeze_ticks,
                system_time_raw,
                freeze_ns,
                channels,
                dac_volts,
                adc_raw,
                flags,
                _reserved,
            ]
        ),
        layout!(
            Stats,
            "stampd_stats_t",
            [
                sequence,
                cycles,
                overruns,
                device_errors,
                reconnects,
                watchdog_trips,
                glitches,
                lost_stamp_cycles,
                wake_latency_min_ns,
                wake_latency_max_ns,
                wake_latency_mean_ns,
                compute_max_ns,
                compute_mean_ns,
                rate_hz,
                uptime_ns,
                controllers,
                estimate_subscribers,
                raw_subscribers,
                rt_obtained,
                _reserved,
                wake_latency_histogram,
                commands_late,
                commands_same_cycle,
                watchdog_cycles,
                command_deadline_ns,
                time_stuck_cycles,
                time_stuck_episodes,
                nonfinite_cycles,
                record_state,
                relay_lost,
                record_cycles,
                record_lost_cycles,
                record_lost_transition_cycles,
                record_refused_rows,
            ]
        ),
        layout!(Command, "stampd_command_t", [sequence, cycle_answered, volts, flags, _reserved]),
        layout!(Units, "stampd_units_t", [per_count, offset, name]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every byte is a named field: no implicit padding, and no field forgotten in the list
    /// (a forgotten one leaves bytes uncovered; the C and Python checks would miss it).
    #[test]
    fn the_fields_cover_every_byte_of_each_type() {
        for t in layouts() {
            let covered: usize = t.fields.iter().map(|f| f.size).sum();
            assert_eq!(covered, t.size, "{}: fields do not cover the struct", t.name);
            let mut end = 0;
            for f in &t.fields {
                assert_eq!(f.offset, end, "{}.{}: a gap before it", t.name, f.name);
                end = f.offset + f.size;
            }
        }
    }
}
