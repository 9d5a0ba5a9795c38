//! The plausible range of every model parameter (the table is on the crate's front page).

use std::f64::consts::TAU;

use crate::{Model, MODEL_FORMAT};

/// The largest encoder resolution a model may be for, counts per revolution (2²⁴: far
/// beyond any incremental encoder; the per-edge table of corrections is allocated at start).
pub const MAX_COUNTS_PER_REV: u32 = 1 << 24;
/// The slowest servo rate a model parsed on its own is checked against, Hz.
pub const MIN_SERVO_HZ: f64 = 1.0;
/// The longest `backlash.lag_s`, seconds.
pub const MAX_BACKLASH_LAG_S: f64 = 1.0;
/// The lowest torsional resonance a `torsion.counts_per_acceleration` may imply, Hz.
const MIN_TORSION_HZ: f64 = 1.0;
/// Counts beyond which `f64` no longer holds every integer.
const MAX_EXACT_COUNT: f64 = 9_007_199_254_740_992.0;

/// What a model's parameters are checked against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limits {
    counts_per_rev: f64,
    servo_hz: f64,
}

impl Limits {
    /// Limits for an encoder of `counts_per_rev` (unknown: the largest) at `servo_hz`
    /// (unknown: the slowest).
    pub(crate) fn new(counts_per_rev: Option<u32>, servo_hz: Option<f64>) -> Self {
        let servo_hz =
            servo_hz.filter(|h| h.is_finite() && *h >= MIN_SERVO_HZ).unwrap_or(MIN_SERVO_HZ);
        Limits { counts_per_rev: f64::from(counts_per_rev.unwrap_or(MAX_COUNTS_PER_REV)), servo_hz }
    }

    fn cycle_s(&self) -> f64 {
        1.0 / self.servo_hz
    }
}

/// A parameter out of range: its dotted key and the reason.
type Fault = (String, String);

fn fault(key: &str, reason: impl Into<String>) -> Result<(), Fault> {
    Err((key.to_string(), reason.into()))
}

fn finite(key: &str, v: f64) -> Result<(), Fault> {
    if v.is_finite() {
        Ok(())
    } else {
        fault(key, format!("{v} is not a finite number"))
    }
}

/// `|v| ≤ max` (finite), or an error saying what the bound means.
fn within(key: &str, v: f64, max: f64, unit: &str, why: &str) -> Result<(), Fault> {
    finite(key, v)?;
    if v.abs() > max {
        return fault(
            key,
            format!("{v} {unit} is outside the plausible range ±{max} {unit}: {why}"),
        );
    }
    Ok(())
}

/// `0 ≤ v ≤ max` (finite): `negative` is the reason given for a negative value, `why` says
/// what the bound means.
fn from_zero_within(
    key: &str,
    v: f64,
    max: f64,
    unit: &str,
    negative: &str,
    why: &str,
) -> Result<(), Fault> {
    finite(key, v)?;
    if v < 0.0 {
        return fault(key, negative);
    }
    within(key, v, max, unit, why)
}

/// Every check of a model: its format and the plausible range of every parameter.
pub(crate) fn check(m: &Model, l: &Limits) -> Result<(), Fault> {
    if m.format != MODEL_FORMAT {
        // Quote a short excerpt: the value may be any length.
        let found: String = m.format.chars().take(40).collect();
        let more = if m.format.chars().nth(40).is_some() { "…" } else { "" };
        return fault("format", format!("is {found:?}{more}, expected {MODEL_FORMAT:?}"));
    }
    match m.counts_per_rev {
        Some(0) => return fault("counts_per_rev", "must be at least 1"),
        Some(c) if c > MAX_COUNTS_PER_REV => {
            return fault(
                "counts_per_rev",
                format!("{c} is more than the largest plausible {MAX_COUNTS_PER_REV}"),
            )
        }
        _ => {}
    }
    within(
        "reference_offset",
        m.reference_offset,
        MAX_EXACT_COUNT,
        "counts",
        "counts beyond 2^53 are not exact",
    )?;
    check_static(m, l)?;
    check_dynamic(m, l)?;
    check_variants(m, l)?;
    if let Some(d) = &m.driven_load {
        check_driven_load(d, l)?;
    }
    if let Some(d) = &m.clock_drift {
        finite("clock_drift.ppm", d.ppm)?;
        if d.ppm.abs() >= 1e5 {
            return fault("clock_drift.ppm", "must be within ±100000 ppm");
        }
    }
    Ok(())
}

/// The driven load's equation: positive stiffness and friction scale, rates a mechanism can
/// have, a gap within a revolution.
fn check_driven_load(d: &crate::DrivenLoad, l: &Limits) -> Result<(), Fault> {
    let k_max = (1e4 * l.servo_hz).powi(2);
    finite("driven_load.stiffness", d.stiffness)?;
    if !(d.stiffness > 0.0 && d.stiffness <= k_max) {
        return fault(
            "driven_load.stiffness",
            format!("must be > 0 and at most {k_max:e} 1/s² (a resonance beyond 10⁴ servo cycles is a rigid shaft)"),
        );
    }
    for (key, v) in [("driven_load.damping", d.damping), ("driven_load.viscous", d.viscous)] {
        within(key, v, 1e9, "1/s", "a decay faster than a nanosecond is no mechanics")?;
        if v < 0.0 {
            return fault(key, "must be >= 0 (negative damping feeds energy in)");
        }
    }
    finite("driven_load.coulomb", d.coulomb)?;
    if d.coulomb < 0.0 {
        return fault("driven_load.coulomb", "must be >= 0");
    }
    finite("driven_load.torque", d.torque)?;
    finite("driven_load.coulomb_velocity", d.coulomb_velocity)?;
    if d.coulomb_velocity <= 0.0 {
        return fault("driven_load.coulomb_velocity", "must be > 0");
    }
    within("driven_load.gap", d.gap, l.counts_per_rev, "counts", "play of more than a revolution")?;
    if d.gap < 0.0 {
        return fault("driven_load.gap", "must be >= 0");
    }
    finite("driven_load.start_rate", d.start_rate)?;
    within(
        "driven_load.start_twist",
        d.start_twist,
        l.counts_per_rev,
        "counts",
        "a twist of more than a revolution",
    )
}

/// The physical variants: play that follows the motion, the twist by acceleration and by
/// velocity, the scale and the drift.
fn check_variants(m: &Model, l: &Limits) -> Result<(), Fault> {
    if let Some(h) = &m.hysteresis {
        within(
            "hysteresis.gap",
            h.gap,
            l.counts_per_rev,
            "counts",
            "play of more than a revolution",
        )?;
    }
    if let Some(t) = &m.inertial_torsion {
        within(
            "inertial_torsion.counts_per_acceleration",
            t.counts_per_acceleration,
            (TAU * MIN_TORSION_HZ).powi(-2),
            "s²",
            "a torsional resonance below 1 Hz",
        )?;
    }
    if let Some(t) = &m.viscous_torsion {
        within(
            "viscous_torsion.counts_per_velocity",
            t.counts_per_velocity,
            1.0,
            "s",
            "the twist would exceed a second's worth of motion",
        )?;
    }
    if let Some(sc) = &m.scale {
        within(
            "scale.error",
            sc.error,
            0.5,
            "",
            "the encoders would disagree by half of every distance (a wrong counts_per_rev, not a ratio error)",
        )?;
        if sc.error.abs() >= 0.5 {
            return fault("scale.error", "must be within ±0.5");
        }
    }
    if let Some(d) = &m.drift {
        finite("drift.offset_per_s", d.offset_per_s)?;
        finite("drift.delay_per_s", d.delay_per_s)?;
    }
    Ok(())
}

/// Eccentricity, quadrature phase and line errors.
fn check_static(m: &Model, l: &Limits) -> Result<(), Fault> {
    if let Some(e) = &m.eccentricity {
        finite("eccentricity.amplitude", e.amplitude)?;
        finite("eccentricity.phase", e.phase)?;
        from_zero_within(
            "eccentricity.amplitude",
            e.amplitude,
            l.counts_per_rev / TAU,
            "counts",
            "must be ≥ 0 (use the phase for the sign)",
            "the disk's centre would be off by more than its radius (counts per revolution / 2π)",
        )?;
    }
    if let Some(q) = &m.quadrature_phase {
        for v in q.offsets {
            half_count("quadrature_phase.offsets", v)?;
        }
    }
    if let Some(t) = &m.line_errors {
        if t.offsets.is_empty() {
            return fault("line_errors.offsets", "must hold one offset per count of a revolution");
        }
        if let Some(c) = m.counts_per_rev.filter(|c| *c as usize != t.offsets.len()) {
            return fault(
                "line_errors.offsets",
                format!("has {} entries but counts_per_rev is {c}", t.offsets.len()),
            );
        }
        for v in &t.offsets {
            half_count("line_errors.offsets", *v)?;
        }
    }
    Ok(())
}

/// An offset of less than half a count.
fn half_count(key: &str, v: f64) -> Result<(), Fault> {
    finite(key, v)?;
    if v.abs() >= 0.5 {
        return fault(
            key,
            format!(
                "{v} counts is outside the plausible range (-0.5, 0.5) counts: the \
                 transition would meet its neighbour"
            ),
        );
    }
    Ok(())
}

/// Delay, torsion and backlash.
fn check_dynamic(m: &Model, l: &Limits) -> Result<(), Fault> {
    let cycle = format!("longer than a servo cycle ({} s at {} Hz)", l.cycle_s(), l.servo_hz);
    if let Some(d) = &m.delay {
        within("delay.seconds", d.seconds, l.cycle_s(), "s", &cycle)?;
    }
    if let Some(t) = &m.torsion {
        within(
            "torsion.counts_per_volt",
            t.counts_per_volt,
            l.counts_per_rev,
            "counts/V",
            "one volt of command would twist the shaft by more than a revolution",
        )?;
        within(
            "torsion.counts_per_acceleration",
            t.counts_per_acceleration,
            (TAU * MIN_TORSION_HZ).powi(-2),
            "s²",
            "a torsional resonance below 1 Hz",
        )?;
        within(
            "torsion.counts_per_velocity",
            t.counts_per_velocity,
            l.cycle_s(),
            "s",
            &format!("a viscous twist acts as a delay, here {cycle}"),
        )?;
    }
    if let Some(b) = &m.backlash {
        within(
            "backlash.gap",
            b.gap,
            l.counts_per_rev,
            "counts",
            "play of more than a revolution",
        )?;
        from_zero_within(
            "backlash.lag_s",
            b.lag_s,
            MAX_BACKLASH_LAG_S,
            "s",
            "must be ≥ 0 s",
            "the motor crosses the gap within a second",
        )?;
    }
    Ok(())
}
