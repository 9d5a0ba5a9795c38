//! An analog sin/cos encoder on channel 1: its two signals with their imperfections, the two
//! simultaneously sampled 12-bit ADCs that read them, and the comparators whose thresholded
//! signals drive channel 1's quadrature counter (the seed thesis's section 1.2.4).
//!
//! Line phase: `τ = (x_read + 0.5 − k) / 4` lines, where `x_read` is the encoder's reading in
//! counts (true position plus eccentricity) and `k = first_quadrant_count`. The ideal signals
//! are `a = sin 2πτ`, `b = cos 2πτ` (the seed's eq. 1-4), so `τ = atan2(a, b) / 2π` and the
//! comparators switch at `τ = 0, ¼, ½, ¾`: `a` rises into count `k`, `b` falls into `k + 1`,
//! `a` falls into `k + 2`, `b` rises into `k + 3` (mod 4). With `k = 0` the counter is a
//! multiple of 4 while `(a, b)` is in the first quadrant, as the seed's eq. 4-1 assumes.

use microgiant::{ADC_MAX, ADC_MID};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::effects::Eccentricity;
use super::error::WorldError;
use super::gaussian::standard_normal;

/// Grid points per line when searching the comparators' switching points.
const SEARCH_GRID: usize = 4096;

/// `[encoders.ch1.analog]`: an analog sin/cos output of channel 1's encoder, read by ADC
/// inputs 1 (`a`) and 2 (`b`); its comparators drive channel 1's counter.
///
/// Signals at line phase `τ` (θ = 2πτ), in ADC codes:
/// `a = mid + amplitude·(sin θ + Σ hₙ sin nθ + offset[0])`,
/// `b = mid + amplitude·(1 + amplitude_mismatch)·(cos(θ + φ) + Σ hₙ cos n(θ + φ) + offset[1])`
/// with φ = `phase_error_deg`, plus Gaussian noise, rounded and saturated to `0..=ADC_MAX` (4095).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analog {
    /// Amplitude of track `a`, ADC codes.
    #[serde(default = "default_amplitude")]
    pub amplitude: f64,
    /// ADC code of the signals' zero (the comparators' threshold).
    #[serde(default = "default_mid")]
    pub mid: f64,
    /// Offset of each track, fraction of its amplitude.
    #[serde(default)]
    pub offset: [f64; 2],
    /// Amplitude of track `b` relative to `a`, minus one.
    #[serde(default)]
    pub amplitude_mismatch: f64,
    /// Quadrature phase error: track `b` leads by `90° + phase_error_deg`, electrical degrees.
    #[serde(default)]
    pub phase_error_deg: f64,
    /// Relative amplitudes of harmonics 2, 3, ... (both tracks).
    #[serde(default)]
    pub harmonics: Vec<f64>,
    /// Variance of the Gaussian noise on `a` and `b`, ADC codes² (the seed measured 1.68
    /// and 3.04).
    #[serde(default = "default_noise")]
    pub noise_variance: [f64; 2],
    /// Counter value mod 4 while `(a, b)` is in the first quadrant (0: aligned as eq. 4-1
    /// assumes).
    #[serde(default)]
    pub first_quadrant_count: u8,
    /// Seed of the noise (default: derived from the scenario seed).
    pub seed: Option<u64>,
}

fn default_amplitude() -> f64 {
    1800.0
}

fn default_mid() -> f64 {
    f64::from(ADC_MID)
}

fn default_noise() -> [f64; 2] {
    [1.68, 3.04]
}

impl Default for Analog {
    fn default() -> Self {
        Self {
            amplitude: default_amplitude(),
            mid: default_mid(),
            offset: [0.0; 2],
            amplitude_mismatch: 0.0,
            phase_error_deg: 0.0,
            harmonics: Vec::new(),
            noise_variance: default_noise(),
            first_quadrant_count: 0,
            seed: None,
        }
    }
}

impl Analog {
    /// The noise-free signals relative to `mid` at line phase `tau`, ADC codes.
    pub fn signals(&self, tau: f64) -> [f64; 2] {
        let th = std::f64::consts::TAU * tau;
        let thb = th + self.phase_error_deg.to_radians();
        let (mut a, mut b) = (th.sin(), thb.cos());
        for (i, h) in self.harmonics.iter().enumerate() {
            let n = (i + 2) as f64;
            a += h * (n * th).sin();
            b += h * (n * thb).cos();
        }
        [
            self.amplitude * (a + self.offset[0]),
            self.amplitude * (1.0 + self.amplitude_mismatch) * (b + self.offset[1]),
        ]
    }

    /// Line phase (lines) of a reading of `x_read` counts.
    pub fn line_position(&self, x_read: f64) -> f64 {
        (x_read + 0.5 - f64::from(self.first_quadrant_count)) / 4.0
    }

    /// Checks every parameter; `key` is the table's dotted path.
    pub(crate) fn check(&self, key: &str) -> Result<(), WorldError> {
        let bad =
            |field: &str, reason: &str| Err(WorldError::invalid(format!("{key}.{field}"), reason));
        if !(self.amplitude.is_finite() && self.amplitude > 0.0) {
            return bad("amplitude", "must be a finite number > 0 (ADC codes)");
        }
        if !(self.mid.is_finite() && (0.0..=f64::from(ADC_MAX)).contains(&self.mid)) {
            return bad("mid", &format!("must lie in 0..={ADC_MAX} (ADC codes)"));
        }
        if !self.offset.iter().all(|o| o.is_finite()) {
            return bad("offset", "must be finite");
        }
        if !(self.amplitude_mismatch.is_finite() && self.amplitude_mismatch > -1.0) {
            return bad("amplitude_mismatch", "must be a finite number > -1");
        }
        if !(self.phase_error_deg.is_finite() && self.phase_error_deg.abs() < 90.0) {
            return bad("phase_error_deg", "must be finite and within ±90°");
        }
        if !self.harmonics.iter().all(|h| h.is_finite()) {
            return bad("harmonics", "must be finite");
        }
        if !self.noise_variance.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return bad("noise_variance", "must be finite numbers >= 0 (ADC codes²)");
        }
        if self.first_quadrant_count > 3 {
            return bad("first_quadrant_count", "must be 0, 1, 2 or 3");
        }
        Ok(())
    }

    /// Where the comparators switch: the shift (counts, later in true angle) of the
    /// transition into count `c`, indexed by `c mod 4`. Errors when a track does not cross
    /// its threshold exactly twice a line (offsets or harmonics too large).
    pub(crate) fn comparator_shifts(&self, key: &str) -> Result<[f64; 4], WorldError> {
        self.check(key)?;
        let mut rising = [None; 2];
        let mut falling = [None; 2];
        let mut crossings = [0_u32; 2];
        let step = 1.0 / SEARCH_GRID as f64;
        // Off the quarters, where the ideal signals are exactly zero.
        let start = 0.2917 * step;
        let mut prev = self.signals(start);
        for i in 1..=SEARCH_GRID {
            let t1 = start + i as f64 * step;
            let now = self.signals(t1);
            for track in 0..2 {
                if (prev[track] < 0.0) != (now[track] < 0.0) {
                    crossings[track] += 1;
                    let up = now[track] >= 0.0;
                    let at = self.refine(track, t1 - step, t1);
                    if up {
                        rising[track] = Some(at);
                    } else {
                        falling[track] = Some(at);
                    }
                }
            }
            prev = now;
        }
        let (Some(ar), Some(af), Some(br), Some(bf)) =
            (rising[0], falling[0], rising[1], falling[1])
        else {
            return Err(WorldError::invalid(key, "a track never crosses its threshold"));
        };
        if crossings != [2, 2] {
            return Err(WorldError::invalid(
                key,
                "a track crosses its threshold more than twice a line (offsets or harmonics too large)",
            ));
        }
        // Quarter j of the line (nominal τ = j/4) is the transition into count k + j.
        let k = usize::from(self.first_quadrant_count);
        let mut out = [0.0; 4];
        for (j, at) in [ar, bf, af, br].into_iter().enumerate() {
            let d = at - j as f64 / 4.0;
            out[(k + j) % 4] = 4.0 * (d - d.round());
        }
        Ok(out)
    }

    /// The zero of `track` in `(lo, hi)`, where it changes sign (bisection).
    fn refine(&self, track: usize, mut lo: f64, mut hi: f64) -> f64 {
        let neg_lo = self.signals(lo)[track] < 0.0;
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if (self.signals(m)[track] < 0.0) == neg_lo {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    }
}

/// The analog channel while the world runs: configuration, eccentricity of the disk it
/// reads, and the noise generator.
#[derive(Clone, Debug)]
pub(crate) struct AnalogSource {
    cfg: Analog,
    ecc: Option<(Eccentricity, f64)>,
    sigma: [f64; 2],
    rng: ChaCha8Rng,
}

impl AnalogSource {
    /// The analog output of an encoder with `counts_per_rev` counts and eccentricity `ecc`.
    pub(crate) fn new(
        cfg: &Analog,
        key: &str,
        counts_per_rev: u32,
        ecc: Option<Eccentricity>,
        seed: u64,
    ) -> Result<Self, WorldError> {
        cfg.check(key)?;
        let k = std::f64::consts::TAU / f64::from(counts_per_rev);
        Ok(Self {
            cfg: cfg.clone(),
            ecc: ecc.map(|e| (e, k)),
            sigma: cfg.noise_variance.map(f64::sqrt),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed.unwrap_or(seed ^ 0x3c6e_f372_fe94_f82b)),
        })
    }

    /// The true line phase at true position `x` counts (eccentricity excluded, as all truth).
    pub(crate) fn line_truth(&self, x: f64) -> f64 {
        self.cfg.line_position(x)
    }

    /// Both ADCs sampled at once at true position `x` counts: raw 12-bit codes.
    pub(crate) fn sample(&mut self, x: f64) -> [u16; 2] {
        let read = match self.ecc {
            Some((e, k)) => x + e.amplitude * (k * x + e.phase).sin(),
            None => x,
        };
        let s = self.cfg.signals(self.cfg.line_position(read));
        let mut out = [0; 2];
        for (o, (v, sigma)) in out.iter_mut().zip(s.iter().zip(self.sigma)) {
            let noisy = self.cfg.mid + v + sigma * standard_normal(&mut self.rng);
            // NaN cannot occur (every parameter is finite); the clamp saturates.
            *o = noisy.round().clamp(0.0, f64::from(ADC_MAX)) as u16;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_comparators_switch_on_the_quarters() {
        let s = Analog::default().comparator_shifts("a").unwrap();
        for v in s {
            assert!(v.abs() < 1e-9, "{s:?}");
        }
    }

    #[test]
    fn an_offset_moves_the_switching_points_of_its_track() {
        let a = Analog { offset: [0.1, 0.0], ..Analog::default() };
        let s = a.comparator_shifts("a").unwrap();
        // sin θ + 0.1 = 0 rises at θ = -asin 0.1: a's rise (count 0) comes early, its fall late.
        let d = 4.0 * (0.1_f64).asin() / std::f64::consts::TAU;
        assert!((s[0] + d).abs() < 1e-9 && (s[2] - d).abs() < 1e-9, "{s:?}");
        assert!(s[1].abs() < 1e-9 && s[3].abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn alignment_rotates_the_pattern() {
        let a = Analog { offset: [0.1, 0.0], first_quadrant_count: 1, ..Analog::default() };
        let s0 = Analog { first_quadrant_count: 0, ..a.clone() }.comparator_shifts("a").unwrap();
        let s1 = a.comparator_shifts("a").unwrap();
        for c in 0..4 {
            assert!((s1[(c + 1) % 4] - s0[c]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_track_that_never_switches_is_refused() {
        let a = Analog { offset: [0.0, 1.5], ..Analog::default() };
        let e = a.comparator_shifts("encoders.ch1.analog").unwrap_err();
        assert!(e.to_string().contains("encoders.ch1.analog"), "{e}");
    }
}
