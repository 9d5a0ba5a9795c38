//! The encoder imperfections a scenario can switch on, each off by default.
//!
//! Sign conventions: an effect either adds a *reading error* (the encoder reads
//! `true + e` counts, so its transitions come `e` counts early in true angle), or *shifts a
//! transition* (the transition lies `s` counts later in true angle than the ideal `c - 0.5`).

use serde::{Deserialize, Serialize};

/// Disk eccentricity: reading error `amplitude · sin(2π x / counts_per_rev + phase)`
/// counts at true position `x` counts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Eccentricity {
    /// Amplitude of the reading error, counts of this channel.
    pub amplitude: f64,
    /// Phase at disk angle zero, radians.
    #[serde(default)]
    pub phase: f64,
}

/// Per-line pitch errors: line `l` of the disk is displaced by `ε_l` counts, so its four
/// transitions lie `ε_l` counts later in true angle. The line of the transition into count
/// `c` is `((c - 1) mod counts_per_rev) div 4`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineErrors {
    /// Explicit displacement of each line, counts; exactly `lines` entries. Added to the
    /// random part.
    pub table: Option<Vec<f64>>,
    /// Standard deviation of independent Gaussian line displacements, counts.
    #[serde(default)]
    pub sigma: f64,
    /// Seed of the random displacements (default: derived from the scenario seed).
    pub seed: Option<u64>,
}

/// Quadrature phase and duty-cycle errors: the four transitions of a line shift by a
/// pattern in `count mod 4` (count after the upward transition: 1 = A rises, 2 = B rises,
/// 3 = A falls, 0 = B falls).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quadrature {
    /// Extra lag of track B behind A, electrical degrees (90° = one count).
    #[serde(default)]
    pub phase_error_deg: f64,
    /// Fraction of a line period that track A is high (ideal 0.5).
    #[serde(default = "half")]
    pub duty_a: f64,
    /// Fraction of a line period that track B is high (ideal 0.5).
    #[serde(default = "half")]
    pub duty_b: f64,
    /// Extra shift of each transition, counts, indexed by `count mod 4`.
    #[serde(default)]
    pub shifts: [f64; 4],
}

fn half() -> f64 {
    0.5
}

impl Default for Quadrature {
    fn default() -> Self {
        Self { phase_error_deg: 0.0, duty_a: 0.5, duty_b: 0.5, shifts: [0.0; 4] }
    }
}

impl Quadrature {
    /// The shift of the transition into count `c`, indexed by `c mod 4`, counts.
    pub fn pattern(&self) -> [f64; 4] {
        let p = self.phase_error_deg / 90.0;
        // A is high over [1.5 - 2 d_a, 1.5 + 2 d_a] of a line, B over the same shifted by 1 + p.
        let a_rise = 1.0 - 2.0 * self.duty_a;
        let a_fall = 2.0 * self.duty_a - 1.0;
        let b_rise = p + 1.0 - 2.0 * self.duty_b;
        let b_fall = p + 2.0 * self.duty_b - 1.0;
        let s = self.shifts;
        [b_fall + s[0], a_rise + s[1], b_rise + s[2], a_fall + s[3]]
    }
}

/// Edge jitter: independent Gaussian noise on each transition time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Jitter {
    /// Standard deviation, seconds (the noise is clipped at ±4 sigma).
    pub sigma: f64,
    /// Seed (default: derived from the scenario seed and the channel).
    pub seed: Option<u64>,
}
