//! Interpolation between the lines of an analog sin/cos encoder (the second seed thesis):
//! the rough intra-line position `τa = atan2(a, b) / 2π` of the offset- and
//! amplitude-normalised ADC samples, unwrapped with the thresholded digital count (eq. 4-1,
//! for any alignment of the counter), corrected by a calibration table `ε(τa)`
//! (eq. 4-16: `τ = τa + ε(τa)`) with linear interpolation.
//!
//! Positions are in lines, in the frame where the ideal signals are `a = sin 2πτ`,
//! `b = cos 2πτ`. A counter aligned as eq. 4-1 assumes reads a multiple of 4 while `(a, b)`
//! is in the first quadrant; `first_quadrant_count` says what it reads instead. In the
//! counter's counts (count `c` the cell centred on `c`) the position is `4τ − 0.5 + k`
//! ([`lines_to_counts`]).

use core::fmt;
use core::ops::{BitOr, BitOrAssign};

use crate::error::EstimatorError;

/// Largest number of points of a [`CalibrationTable`].
pub const MAX_CALIBRATION_POINTS: usize = 1024;

/// The largest ADC code [`AnalogConfig::default`] assumes: a 12-bit converter, the
/// MicroGiant's (the daemon checks at compile time that it is `microgiant::ADC_MAX`).
pub const DEFAULT_ADC_MAX: u16 = 4095;

/// The rough intra-line position `τa = atan2(a, b) / 2π` of normalised signals, in `[0, 1)`
/// (the seed's eq. 1-5, shifted from `[-½, ½)`).
pub fn rough_tau(a: f64, b: f64) -> f64 {
    let t = a.atan2(b) / core::f64::consts::TAU;
    let t = if t < 0.0 { t + 1.0 } else { t };
    // -0.0 and rounding just below zero both land on 1.0: the same point of the circle.
    if t >= 1.0 {
        0.0
    } else {
        t
    }
}

/// Merges the rough intra-line position `tau_a` (`[0, 1)`) with the digital count: the
/// whole line that puts `n + tau_a` nearest the centre of the counter's quarter line
/// (the unwrapping of eq. 4-1, for a counter that reads `first_quadrant_count` mod 4 in
/// the first quadrant). Lines.
pub fn merge_with_count(tau_a: f64, count: i64, first_quadrant_count: u8) -> f64 {
    let quarter_centre = digital_lines(count, first_quadrant_count) + 0.125;
    (quarter_centre - tau_a).round() + tau_a
}

/// The digital position of `count`, lines: the start of its quarter line.
pub fn digital_lines(count: i64, first_quadrant_count: u8) -> f64 {
    (count - i64::from(first_quadrant_count)) as f64 / 4.0
}

/// A position in lines as counts of the quadrature counter (cell `c` centred on `c`).
pub fn lines_to_counts(lines: f64, first_quadrant_count: u8) -> f64 {
    4.0 * lines - 0.5 + f64::from(first_quadrant_count)
}

/// The correction `ε(τa)` of an encoder: `N` values at `τa = i / N`, `i = 0..N`, lines,
/// linearly interpolated around the circle. Fixed size, so it lives in the servo loop.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationTable {
    points: [f64; MAX_CALIBRATION_POINTS],
    len: usize,
}

impl CalibrationTable {
    /// The table without correction (`ε = 0`).
    pub const fn none() -> Self {
        Self { points: [0.0; MAX_CALIBRATION_POINTS], len: 0 }
    }

    /// A table of `points` (1 to [`MAX_CALIBRATION_POINTS`] finite values, each within ±½
    /// line); [`EstimatorError::BadParameter`] otherwise.
    pub fn new(points: &[f64]) -> Result<Self, EstimatorError> {
        let ok = !points.is_empty()
            && points.len() <= MAX_CALIBRATION_POINTS
            && points.iter().all(|p| p.is_finite() && p.abs() <= 0.5);
        if !ok {
            return Err(EstimatorError::BadParameter);
        }
        let mut t = Self::none();
        t.points[..points.len()].copy_from_slice(points);
        t.len = points.len();
        Ok(t)
    }

    /// Number of points (0: no correction).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the table corrects nothing.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `ε(tau_a)`, lines, for `tau_a` in `[0, 1)` (other values wrap).
    pub fn correction(&self, tau_a: f64) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let x = (tau_a - tau_a.floor()) * self.len as f64;
        let i = x.floor();
        let f = x - i;
        // x < len, but rounding of a tau just below 1 can land on len itself.
        let i = (i as usize) % self.len;
        let j = (i + 1) % self.len;
        self.points[i] + f * (self.points[j] - self.points[i])
    }
}

impl Default for CalibrationTable {
    fn default() -> Self {
        Self::none()
    }
}

/// How to read the ADC samples of an analog encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalogConfig {
    /// ADC code of each signal's zero (the offsets), `[a, b]`.
    pub center: [f64; 2],
    /// Amplitude of each signal, ADC codes.
    pub amplitude: [f64; 2],
    /// The counter's value mod 4 while `(a, b)` is in the first quadrant (0 to 3).
    pub first_quadrant_count: u8,
    /// Largest ADC code; a sample at 0 or at it is saturated.
    pub adc_max: u16,
    /// Smallest normalised radius `√(a² + b²)` taken as a signal (ideal: 1).
    pub min_radius: f64,
    /// A channel whose code has not changed for this many samples is dead (0: never by
    /// time alone). A live ADC has noise: with the seed's variances the same code comes
    /// back with a probability of about 0.2, so 20 samples in a row do not happen by
    /// chance. A channel that stays put while the counter moves two counts is dead too.
    pub stuck_samples: u32,
    /// Largest deviation of the normalised radius from 1 before the sample is taken as
    /// distorted (a stuck or mis-scaled channel, interference), fraction.
    pub max_radius_error: f64,
    /// Largest distance, lines, of the analog position from the centre of the counter's
    /// quarter line before the two are said to disagree (ideal: at most 0.125).
    pub max_disagreement: f64,
}

impl Default for AnalogConfig {
    /// A 12-bit ADC centred at 2048 with signals of 1800 codes, counter aligned.
    fn default() -> Self {
        Self {
            center: [f64::from(DEFAULT_ADC_MAX / 2 + 1); 2],
            amplitude: [1800.0; 2],
            first_quadrant_count: 0,
            adc_max: DEFAULT_ADC_MAX,
            min_radius: 0.25,
            stuck_samples: 20,
            max_radius_error: 0.35,
            max_disagreement: 0.3,
        }
    }
}

impl AnalogConfig {
    fn check(&self) -> Result<(), EstimatorError> {
        let ok = self.center.iter().all(|c| c.is_finite())
            && self.amplitude.iter().all(|a| a.is_finite() && *a > 0.0)
            && self.first_quadrant_count < 4
            && self.adc_max > 0
            && self.min_radius.is_finite()
            && self.min_radius >= 0.0
            && self.max_radius_error.is_finite()
            && self.max_radius_error > 0.0
            && self.max_disagreement.is_finite()
            && self.max_disagreement > 0.125
            && self.max_disagreement < 0.5;
        if ok {
            Ok(())
        } else {
            Err(EstimatorError::BadParameter)
        }
    }
}

/// What is wrong with an analog sample, one bit each, stable across versions (they travel
/// in shared memory as a `u32`).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct AnalogFlags(u32);

impl AnalogFlags {
    /// No flag set: the position is the corrected analog one.
    pub const NONE: AnalogFlags = AnalogFlags(0);
    /// An ADC sample is at the end of its range (0 or `adc_max`).
    pub const SATURATED: AnalogFlags = AnalogFlags(1 << 0);
    /// A channel is dead: its code did not change for `stuck_samples` samples, or while the
    /// counter moved two counts.
    pub const DEAD_CHANNEL: AnalogFlags = AnalogFlags(1 << 1);
    /// The signals are at the centre (radius below `min_radius`): no angle.
    pub const ZERO_RADIUS: AnalogFlags = AnalogFlags(1 << 2);
    /// The analog position is further than `max_disagreement` from the counter's quarter.
    pub const DISAGREES_WITH_COUNT: AnalogFlags = AnalogFlags(1 << 3);
    /// The calibration table is empty: the position is the rough one.
    pub const UNCALIBRATED: AnalogFlags = AnalogFlags(1 << 4);
    /// The analog position is not usable (any other flag except `UNCALIBRATED`): the
    /// position is the digital one, the centre of the counter's quarter line.
    pub const INVALID: AnalogFlags = AnalogFlags(1 << 5);
    /// The normalised radius is further than `max_radius_error` from 1 (but not at the
    /// centre): a stuck or mis-scaled channel, or interference.
    pub const BAD_RADIUS: AnalogFlags = AnalogFlags(1 << 6);

    /// The raw bits.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// Flags from raw bits (unknown bits are kept).
    pub const fn from_bits(bits: u32) -> AnalogFlags {
        AnalogFlags(bits)
    }

    /// Whether every flag of `other` is set in `self`.
    pub const fn contains(self, other: AnalogFlags) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl BitOr for AnalogFlags {
    type Output = AnalogFlags;
    fn bitor(self, rhs: AnalogFlags) -> AnalogFlags {
        AnalogFlags(self.0 | rhs.0)
    }
}

impl BitOrAssign for AnalogFlags {
    fn bitor_assign(&mut self, rhs: AnalogFlags) {
        self.0 |= rhs.0;
    }
}

const NAMES: [(AnalogFlags, &str); 7] = [
    (AnalogFlags::SATURATED, "SATURATED"),
    (AnalogFlags::DEAD_CHANNEL, "DEAD_CHANNEL"),
    (AnalogFlags::ZERO_RADIUS, "ZERO_RADIUS"),
    (AnalogFlags::DISAGREES_WITH_COUNT, "DISAGREES_WITH_COUNT"),
    (AnalogFlags::UNCALIBRATED, "UNCALIBRATED"),
    (AnalogFlags::INVALID, "INVALID"),
    (AnalogFlags::BAD_RADIUS, "BAD_RADIUS"),
];

impl fmt::Debug for AnalogFlags {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("NONE");
        }
        let mut sep = "";
        for (flag, name) in NAMES {
            if self.contains(flag) {
                write!(f, "{sep}{name}")?;
                sep = "|";
            }
        }
        Ok(())
    }
}

/// One analog sample's result.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AnalogEstimate {
    /// High-resolution position, lines: the corrected analog position, or with
    /// [`AnalogFlags::INVALID`] the centre of the counter's quarter line.
    pub position: f64,
    /// The rough position of eq. 4-1 (uncorrected), lines.
    pub rough: f64,
    /// The rough intra-line position `τa`, `[0, 1)`.
    pub tau_a: f64,
    /// Normalised radius of the sample (ideal: 1).
    pub radius: f64,
    /// What is wrong, if anything.
    pub flags: AnalogFlags,
}

/// Runs the interpolation sample by sample: no allocation, fixed work per sample.
#[derive(Clone, Debug)]
pub struct AnalogInterpolator {
    cfg: AnalogConfig,
    table: CalibrationTable,
    last: Option<Held>,
}

/// What each channel's code was when it last changed.
#[derive(Clone, Copy, Debug)]
struct Held {
    adc: [u16; 2],
    since: [u32; 2],
    count_then: [i64; 2],
}

impl AnalogInterpolator {
    /// An interpolator reading samples as `cfg` says, corrected by `table`
    /// ([`EstimatorError::BadParameter`] for a configuration out of range).
    pub fn new(cfg: AnalogConfig, table: CalibrationTable) -> Result<Self, EstimatorError> {
        cfg.check()?;
        Ok(Self { cfg, table, last: None })
    }

    /// The configuration.
    pub fn config(&self) -> &AnalogConfig {
        &self.cfg
    }

    /// The calibration table.
    pub fn table(&self) -> &CalibrationTable {
        &self.table
    }

    /// Forgets the channel history (after a reconnect).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The position from one pair of simultaneous ADC samples `adc = [a, b]` and the
    /// unwrapped quadrature `count` latched with them.
    pub fn update(&mut self, adc: [u16; 2], count: i64) -> AnalogEstimate {
        let mut flags = self.dead_channels(adc, count);
        let c = &self.cfg;
        if adc.iter().any(|&v| v == 0 || v >= c.adc_max) {
            flags |= AnalogFlags::SATURATED;
        }
        let a = (f64::from(adc[0]) - c.center[0]) / c.amplitude[0];
        let b = (f64::from(adc[1]) - c.center[1]) / c.amplitude[1];
        let radius = a.hypot(b);
        if radius < c.min_radius {
            flags |= AnalogFlags::ZERO_RADIUS;
        } else if (radius - 1.0).abs() > c.max_radius_error {
            flags |= AnalogFlags::BAD_RADIUS;
        }
        let tau_a = rough_tau(a, b);
        let k = c.first_quadrant_count;
        let rough = merge_with_count(tau_a, count, k);
        let centre = digital_lines(count, k) + 0.125;
        if (rough - centre).abs() > c.max_disagreement {
            flags |= AnalogFlags::DISAGREES_WITH_COUNT;
        }
        let position = if flags.is_empty() {
            rough + self.table.correction(tau_a)
        } else {
            flags |= AnalogFlags::INVALID;
            centre
        };
        if self.table.is_empty() {
            flags |= AnalogFlags::UNCALIBRATED;
        }
        AnalogEstimate { position, rough, tau_a, radius, flags }
    }

    /// Tracks how long each channel's code has stood still.
    fn dead_channels(&mut self, adc: [u16; 2], count: i64) -> AnalogFlags {
        let stuck = self.cfg.stuck_samples;
        let Some(held) = &mut self.last else {
            self.last = Some(Held { adc, since: [0; 2], count_then: [count; 2] });
            return AnalogFlags::NONE;
        };
        let mut dead = false;
        for (ch, &code) in adc.iter().enumerate() {
            if code != held.adc[ch] {
                held.adc[ch] = code;
                held.since[ch] = 0;
                held.count_then[ch] = count;
                continue;
            }
            held.since[ch] = held.since[ch].saturating_add(1);
            let by_time = stuck > 0 && held.since[ch] >= stuck;
            let by_motion = count.abs_diff(held.count_then[ch]) >= 2;
            dead |= by_time || by_motion;
        }
        if dead {
            AnalogFlags::DEAD_CHANNEL
        } else {
            AnalogFlags::NONE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rough_tau_follows_the_seed_quadrants() {
        assert_eq!(rough_tau(0.0, 1.0), 0.0);
        assert!((rough_tau(1.0, 0.0) - 0.25).abs() < 1e-15);
        assert!((rough_tau(0.0, -1.0) - 0.5).abs() < 1e-15);
        assert!((rough_tau(-1.0, 0.0) - 0.75).abs() < 1e-15);
        assert_eq!(rough_tau(-0.0, 1.0), 0.0);
        assert!(rough_tau(-1e-300, 1.0) < 1.0);
    }

    #[test]
    fn the_seeds_table_1_examples_unwrap_alike() {
        // (p_d, τa in [-½, ½), p_a) from table 1 of the seed; counts = 4 p_d.
        for (pd, tau, pa) in [
            (12.25, 0.33, 12.33),
            (12.75, -0.20, 12.80),
            (-6.25, -0.33, -6.33),
            (-6.75, 0.20, -6.80),
        ] {
            let count = (4.0_f64 * pd) as i64;
            let t = if tau < 0.0 { tau + 1.0 } else { tau };
            let got = merge_with_count(t, count, 0);
            assert!((got - pa).abs() < 1e-12, "{pd}: {got}");
        }
    }
}
