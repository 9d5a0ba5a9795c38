//! One incremental encoder: its resolution, where it sits, its imperfections, and the true
//! angle of each of its transitions.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::analog::Analog;
use super::effects::{Eccentricity, Jitter, LineErrors, Quadrature};
use super::error::WorldError;
use super::gaussian::standard_normal;

/// Which end of the shaft an encoder disk is mounted on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mount {
    /// The motor end (inertia `plant.motor`).
    Motor,
    /// The load end, behind the shaft spring and play (inertia `plant.load`).
    Load,
}

/// An encoder channel as a scenario describes it; every effect is off unless given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Lines per revolution (4 quadrature counts each).
    pub lines: u32,
    /// Which end of the shaft it reads.
    pub mount: Mount,
    /// Reading of the disk at shaft angle zero, counts (shifts the whole scale).
    #[serde(default)]
    pub offset: f64,
    /// Turns of the disk per turn of its shaft end (1: mounted directly). Another value is a
    /// gear or belt not as declared, or a line count not as declared: the recording still
    /// says `lines`, so the encoders disagree in proportion to the distance travelled.
    #[serde(default = "one")]
    pub ratio: f64,
    /// Disk eccentricity.
    pub eccentricity: Option<Eccentricity>,
    /// Per-line pitch errors.
    pub line_errors: Option<LineErrors>,
    /// Quadrature phase and duty-cycle errors.
    pub quadrature: Option<Quadrature>,
    /// Edge-time jitter.
    pub jitter: Option<Jitter>,
    /// An analog sin/cos output whose comparators drive this channel's counter (channel 1
    /// only: the device has two ADC inputs).
    pub analog: Option<Analog>,
}

impl EncoderConfig {
    /// An ideal encoder with `lines` lines on the given end.
    pub fn ideal(lines: u32, mount: Mount) -> Self {
        Self {
            lines,
            mount,
            offset: 0.0,
            ratio: 1.0,
            eccentricity: None,
            line_errors: None,
            quadrature: None,
            jitter: None,
            analog: None,
        }
    }

    /// Quadrature counts per revolution.
    pub fn counts_per_rev(&self) -> u32 {
        self.lines.saturating_mul(4)
    }
}

fn one() -> f64 {
    1.0
}

/// The transition thresholds of one encoder: the true position (counts) at which the count
/// changes between `c - 1` and `c`, for every `c`.
#[derive(Clone, Debug)]
pub(crate) struct Thresholds {
    cpr: i64,
    /// Threshold of count `j` for `j` in `0..cpr` (`None` for an ideal encoder: `j - 0.5`).
    table: Option<Vec<f64>>,
}

impl Thresholds {
    /// Builds the thresholds of `cfg`; `key` names the channel in errors, `seed` seeds
    /// random line errors.
    pub(crate) fn new(cfg: &EncoderConfig, key: &str, seed: u64) -> Result<Self, WorldError> {
        if cfg.lines == 0 || cfg.lines > 1 << 28 {
            return Err(WorldError::invalid(format!("{key}.lines"), "must be between 1 and 2^28"));
        }
        let cpr = i64::from(cfg.counts_per_rev());
        let shifts = transition_shifts(cfg, key, seed)?;
        let ecc = cfg.eccentricity;
        if let Some(e) = ecc {
            check_finite(e.amplitude, &format!("{key}.eccentricity.amplitude"))?;
            check_finite(e.phase, &format!("{key}.eccentricity.phase"))?;
        }
        let table = match (shifts, ecc) {
            (None, None) => None,
            (shifts, ecc) => Some(build_table(cpr, shifts.as_deref(), ecc)),
        };
        let th = Self { cpr, table };
        th.check_monotone(key)?;
        Ok(th)
    }

    /// Threshold of count `c`: the true position at which the count changes between
    /// `c - 1` and `c`.
    #[inline]
    pub(crate) fn level(&self, c: i64) -> f64 {
        match &self.table {
            None => c as f64 - 0.5,
            Some(t) => {
                let rev = c.div_euclid(self.cpr);
                let j = c.rem_euclid(self.cpr) as usize;
                (rev * self.cpr) as f64 + t[j]
            }
        }
    }

    /// The count at true position `x`: the largest `c` whose threshold is at or below `x`.
    pub(crate) fn count_at(&self, x: f64) -> i64 {
        let mut c = (x + 0.5).floor() as i64;
        while self.level(c) > x {
            c -= 1;
        }
        while self.level(c + 1) <= x {
            c += 1;
        }
        c
    }

    fn check_monotone(&self, key: &str) -> Result<(), WorldError> {
        let Some(t) = &self.table else {
            return Ok(());
        };
        let wraps = t.windows(2).all(|w| w[1] > w[0]) && t[0] + self.cpr as f64 > t[t.len() - 1];
        if t.iter().all(|v| v.is_finite()) && wraps {
            Ok(())
        } else {
            Err(WorldError::invalid(
                key.to_string(),
                "the effects move a transition past its neighbour (keep their sum well below \
                 one count)",
            ))
        }
    }
}

fn check_finite(v: f64, key: &str) -> Result<(), WorldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(WorldError::invalid(key.to_string(), "must be a finite number"))
    }
}

/// The shift of every transition `j` in `0..cpr` from line and quadrature errors, or `None`
/// when both are off.
fn transition_shifts(
    cfg: &EncoderConfig,
    key: &str,
    seed: u64,
) -> Result<Option<Vec<f64>>, WorldError> {
    if cfg.line_errors.is_none() && cfg.quadrature.is_none() && cfg.analog.is_none() {
        return Ok(None);
    }
    let cpr = cfg.counts_per_rev() as usize;
    let lines = cfg.lines as usize;
    let mut per_line = vec![0.0; lines];
    if let Some(le) = &cfg.line_errors {
        line_displacements(le, key, seed, &mut per_line)?;
    }
    let pattern = match &cfg.quadrature {
        Some(q) => {
            for (name, v) in
                [("phase_error_deg", q.phase_error_deg), ("duty_a", q.duty_a), ("duty_b", q.duty_b)]
            {
                check_finite(v, &format!("{key}.quadrature.{name}"))?;
            }
            if !(q.duty_a > 0.0 && q.duty_a < 1.0 && q.duty_b > 0.0 && q.duty_b < 1.0) {
                return Err(WorldError::invalid(
                    format!("{key}.quadrature.duty_a/duty_b"),
                    "duty cycles must lie strictly between 0 and 1",
                ));
            }
            q.pattern()
        }
        None => [0.0; 4],
    };
    // The comparators on the analog signals switch where those signals cross their
    // threshold, not on the ideal quarters.
    let pattern = match &cfg.analog {
        Some(a) => {
            let s = a.comparator_shifts(&format!("{key}.analog"))?;
            [0, 1, 2, 3].map(|i| pattern[i] + s[i])
        }
        None => pattern,
    };
    let shifts = (0..cpr)
        .map(|j| {
            let line = (j + cpr - 1) % cpr / 4;
            per_line[line] + pattern[j % 4]
        })
        .collect();
    Ok(Some(shifts))
}

fn line_displacements(
    le: &LineErrors,
    key: &str,
    seed: u64,
    out: &mut [f64],
) -> Result<(), WorldError> {
    if !(le.sigma.is_finite() && le.sigma >= 0.0) {
        return Err(WorldError::invalid(
            format!("{key}.line_errors.sigma"),
            "must be a finite number >= 0",
        ));
    }
    if let Some(table) = &le.table {
        if table.len() != out.len() {
            return Err(WorldError::invalid(
                format!("{key}.line_errors.table"),
                format!("has {} entries; the encoder has {} lines", table.len(), out.len()),
            ));
        }
        out.copy_from_slice(table);
    }
    if le.sigma > 0.0 {
        let mut rng = ChaCha8Rng::seed_from_u64(le.seed.unwrap_or(seed));
        for v in out.iter_mut() {
            *v += le.sigma * standard_normal(&mut rng);
        }
    }
    Ok(())
}

/// Thresholds of counts `0..cpr` from transition shifts and eccentricity.
fn build_table(cpr: i64, shifts: Option<&[f64]>, ecc: Option<Eccentricity>) -> Vec<f64> {
    let k = std::f64::consts::TAU / cpr as f64;
    (0..cpr)
        .map(|j| {
            let target = j as f64 - 0.5 + shifts.map_or(0.0, |s| s[j as usize]);
            match ecc {
                None => target,
                // Solve x + A sin(k x + φ) = target by Newton (A k < 1 keeps it monotone).
                Some(e) => {
                    let mut x = target;
                    for _ in 0..50 {
                        let g = x + e.amplitude * (k * x + e.phase).sin() - target;
                        let dg = 1.0 + e.amplitude * k * (k * x + e.phase).cos();
                        let step = g / dg;
                        x -= step;
                        if step.abs() < 1e-13 {
                            break;
                        }
                    }
                    x
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_levels_and_counts() {
        let th = Thresholds::new(&EncoderConfig::ideal(100, Mount::Motor), "ch1", 0).unwrap();
        assert_eq!(th.level(3), 2.5);
        assert_eq!(th.level(-400), -400.5);
        assert_eq!(th.count_at(2.5), 3);
        assert_eq!(th.count_at(2.4999), 2);
        assert_eq!(th.count_at(-0.6), -1);
    }

    #[test]
    fn eccentric_levels_follow_the_reading_error() {
        let mut cfg = EncoderConfig::ideal(100, Mount::Motor);
        cfg.eccentricity = Some(Eccentricity { amplitude: 0.2, phase: 0.0 });
        let th = Thresholds::new(&cfg, "ch1", 0).unwrap();
        // Reading at the threshold equals c - 0.5.
        for c in [-1000_i64, 1, 57, 100, 399, 400, 12345] {
            let x = th.level(c);
            let reading = x + 0.2 * (std::f64::consts::TAU * x / 400.0).sin();
            assert!((reading - (c as f64 - 0.5)).abs() < 1e-9, "{c}");
        }
    }

    #[test]
    fn too_large_effects_are_rejected_naming_the_channel() {
        let mut cfg = EncoderConfig::ideal(100, Mount::Motor);
        cfg.quadrature = Some(Quadrature { phase_error_deg: 120.0, ..Quadrature::default() });
        let err = Thresholds::new(&cfg, "encoders.ch1", 0).unwrap_err();
        assert!(err.to_string().contains("encoders.ch1"), "{err}");
    }
}
