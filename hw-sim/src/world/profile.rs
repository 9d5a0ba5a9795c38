//! Prescribed motion: the shaft angle as an analytic function of time, for scenarios where
//! the dynamics are not the point.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use super::error::WorldError;

/// A prescribed shaft angle `x(t)`, radians: base motion (constant velocity and
/// acceleration, or piecewise segments) plus sine terms plus an optional chirp.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileConfig {
    /// Angle at `t = 0`, rad.
    #[serde(default)]
    pub x0: f64,
    /// Constant base velocity, rad/s (not with `segments`).
    #[serde(default)]
    pub velocity: f64,
    /// Constant base acceleration, rad/s² (a ramp; not with `segments`).
    #[serde(default)]
    pub acceleration: f64,
    /// Sine terms added to the base motion.
    #[serde(default)]
    pub sine: Vec<SineTerm>,
    /// Piecewise base motion: consecutive segments of linearly changing velocity; after the
    /// last one the velocity stays at its end value.
    #[serde(default)]
    pub segments: Vec<SegmentConfig>,
    /// A linear frequency sweep added to the base motion.
    pub chirp: Option<Chirp>,
}

/// `amplitude · sin(2π f t + phase)`; give either `amplitude` (rad) or
/// `velocity_amplitude` (rad/s, the thesis' "A = 10 rad/s").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineTerm {
    /// Position amplitude, rad.
    pub amplitude: Option<f64>,
    /// Velocity amplitude, rad/s (position amplitude `velocity_amplitude / (2π f)`).
    pub velocity_amplitude: Option<f64>,
    /// Frequency, Hz.
    pub frequency: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
}

/// One piece of base motion with velocity changing linearly from `v_start` to `v_end`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentConfig {
    /// Length of the segment, s.
    pub duration: f64,
    /// Velocity at the start, rad/s (default: the previous segment's end, or 0).
    pub v_start: Option<f64>,
    /// Velocity at the end, rad/s (default: `v_start`).
    pub v_end: Option<f64>,
}

/// `amplitude · sin(φ(t))` with instantaneous frequency sweeping linearly from `f_start`
/// to `f_end` over `duration`, then staying at `f_end`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chirp {
    /// Position amplitude, rad.
    pub amplitude: f64,
    /// Start frequency, Hz.
    pub f_start: f64,
    /// End frequency, Hz.
    pub f_end: f64,
    /// Sweep time, s.
    pub duration: f64,
}

#[derive(Clone, Copy, Debug)]
struct Piece {
    t0: f64,
    x0: f64,
    v0: f64,
    a: f64,
}

#[derive(Clone, Copy, Debug)]
struct Sine {
    amp: f64,
    omega: f64,
    phase: f64,
}

/// A validated prescribed profile, evaluated in radians.
#[derive(Clone, Debug)]
pub(crate) struct Profile {
    pieces: Vec<Piece>,
    sines: Vec<Sine>,
    chirp: Option<Chirp>,
    breaks: Vec<f64>,
    max_freq: f64,
}

const KEY: &str = "plant.profile";

impl Profile {
    /// Validates `cfg`.
    pub(crate) fn new(cfg: &ProfileConfig) -> Result<Self, WorldError> {
        finite(cfg.x0, "x0")?;
        finite(cfg.velocity, "velocity")?;
        finite(cfg.acceleration, "acceleration")?;
        let (pieces, breaks) = base_pieces(cfg)?;
        let mut max_freq: f64 = 0.0;
        let sines = cfg
            .sine
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let sine = sine_term(s, i)?;
                max_freq = max_freq.max(s.frequency);
                Ok(sine)
            })
            .collect::<Result<Vec<_>, WorldError>>()?;
        let mut breaks = breaks;
        if let Some(c) = cfg.chirp {
            for (name, v) in
                [("amplitude", c.amplitude), ("f_start", c.f_start), ("f_end", c.f_end)]
            {
                finite(v, &format!("chirp.{name}"))?;
            }
            if !(c.duration.is_finite() && c.duration > 0.0) {
                return Err(WorldError::invalid(format!("{KEY}.chirp.duration"), "must be > 0"));
            }
            max_freq = max_freq.max(c.f_start.abs()).max(c.f_end.abs());
            breaks.push(c.duration);
        }
        breaks.sort_by(f64::total_cmp);
        Ok(Self { pieces, sines, chirp: cfg.chirp, breaks, max_freq })
    }

    /// The highest frequency in the profile, Hz (the integration step must resolve it).
    pub(crate) fn max_frequency(&self) -> f64 {
        self.max_freq
    }

    /// The first time strictly inside `(t0, t1)` where the acceleration may jump, if any.
    pub(crate) fn break_in(&self, t0: f64, t1: f64) -> Option<f64> {
        self.breaks.iter().copied().find(|b| *b > t0 && *b < t1)
    }

    /// Angle, velocity and acceleration at `t`: rad, rad/s, rad/s².
    #[inline]
    pub(crate) fn eval(&self, t: f64) -> (f64, f64, f64) {
        let p = self.piece_at(t);
        let dt = t - p.t0;
        let mut x = p.x0 + dt * (p.v0 + 0.5 * p.a * dt);
        let mut v = p.v0 + p.a * dt;
        let mut a = p.a;
        for s in &self.sines {
            let (sn, cs) = (s.omega * t + s.phase).sin_cos();
            x += s.amp * sn;
            v += s.amp * s.omega * cs;
            a -= s.amp * s.omega * s.omega * sn;
        }
        if let Some(c) = &self.chirp {
            let (ph, w, dw) = chirp_phase(c, t);
            let (sn, cs) = ph.sin_cos();
            x += c.amplitude * sn;
            v += c.amplitude * w * cs;
            a += c.amplitude * (dw * cs - w * w * sn);
        }
        (x, v, a)
    }

    fn piece_at(&self, t: f64) -> &Piece {
        // Few segments: a linear scan from the back is fast enough and branch-friendly.
        let i = self.pieces.iter().rposition(|p| p.t0 <= t).unwrap_or(0);
        &self.pieces[i]
    }
}

/// Phase, angular frequency and its derivative of a chirp at `t`.
fn chirp_phase(c: &Chirp, t: f64) -> (f64, f64, f64) {
    let rate = (c.f_end - c.f_start) / c.duration;
    if t <= c.duration {
        let ph = TAU * (c.f_start * t + 0.5 * rate * t * t);
        (ph, TAU * (c.f_start + rate * t), TAU * rate)
    } else {
        let ph_end = TAU * (c.f_start * c.duration + 0.5 * rate * c.duration * c.duration);
        (ph_end + TAU * c.f_end * (t - c.duration), TAU * c.f_end, 0.0)
    }
}

fn finite(v: f64, name: &str) -> Result<(), WorldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(WorldError::invalid(format!("{KEY}.{name}"), "must be a finite number"))
    }
}

fn sine_term(s: &SineTerm, i: usize) -> Result<Sine, WorldError> {
    let key = format!("sine.{i}");
    if !(s.frequency.is_finite() && s.frequency > 0.0) {
        return Err(WorldError::invalid(format!("{KEY}.{key}.frequency"), "must be > 0"));
    }
    finite(s.phase, &format!("{key}.phase"))?;
    let omega = TAU * s.frequency;
    let amp = match (s.amplitude, s.velocity_amplitude) {
        (Some(a), None) => a,
        (None, Some(va)) => va / omega,
        _ => {
            return Err(WorldError::invalid(
                format!("{KEY}.{key}"),
                "give exactly one of `amplitude` (rad) and `velocity_amplitude` (rad/s)",
            ))
        }
    };
    finite(amp, &format!("{key}.amplitude"))?;
    Ok(Sine { amp, omega, phase: s.phase })
}

fn base_pieces(cfg: &ProfileConfig) -> Result<(Vec<Piece>, Vec<f64>), WorldError> {
    let first = Piece { t0: 0.0, x0: cfg.x0, v0: cfg.velocity, a: cfg.acceleration };
    if cfg.segments.is_empty() {
        return Ok((vec![first], Vec::new()));
    }
    if cfg.velocity != 0.0 || cfg.acceleration != 0.0 {
        return Err(WorldError::invalid(
            format!("{KEY}.segments"),
            "give either `segments` or `velocity`/`acceleration`, not both",
        ));
    }
    let mut pieces = Vec::with_capacity(cfg.segments.len() + 1);
    let mut breaks = Vec::with_capacity(cfg.segments.len());
    let (mut t, mut x, mut v) = (0.0, cfg.x0, 0.0);
    for (i, s) in cfg.segments.iter().enumerate() {
        if !(s.duration.is_finite() && s.duration > 0.0) {
            return Err(WorldError::invalid(format!("{KEY}.segments.{i}.duration"), "must be > 0"));
        }
        let v0 = s.v_start.unwrap_or(v);
        let v1 = s.v_end.unwrap_or(v0);
        finite(v0, &format!("segments.{i}.v_start"))?;
        finite(v1, &format!("segments.{i}.v_end"))?;
        let a = (v1 - v0) / s.duration;
        pieces.push(Piece { t0: t, x0: x, v0, a });
        x += s.duration * (v0 + 0.5 * a * s.duration);
        t += s.duration;
        v = v1;
        breaks.push(t);
    }
    pieces.push(Piece { t0: t, x0: x, v0: v, a: 0.0 });
    Ok((pieces, breaks))
}

/// 100 rad/s with a ±10 rad/s velocity ripple at 200 Hz (the unit tests' cruise).
#[cfg(test)]
pub(crate) fn cruise_with_ripple() -> ProfileConfig {
    ProfileConfig {
        velocity: 100.0,
        sine: vec![SineTerm {
            amplitude: None,
            velocity_amplitude: Some(10.0),
            frequency: 200.0,
            phase: 0.0,
        }],
        ..ProfileConfig::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cruise_with_ripple() {
        let p = Profile::new(&super::cruise_with_ripple()).unwrap();
        let (x, v, _) = p.eval(0.0);
        assert_eq!(x, 0.0);
        assert!((v - 110.0).abs() < 1e-9);
    }

    #[test]
    fn segments_are_continuous() {
        let p = Profile::new(&ProfileConfig {
            segments: vec![
                SegmentConfig { duration: 1.0, v_start: Some(0.0), v_end: Some(2.0) },
                SegmentConfig { duration: 1.0, v_start: None, v_end: Some(-2.0) },
            ],
            ..ProfileConfig::default()
        })
        .unwrap();
        assert!((p.eval(1.0).0 - 1.0).abs() < 1e-12);
        assert!((p.eval(2.0).0 - 1.0).abs() < 1e-12);
        assert!((p.eval(3.0).0 + 1.0).abs() < 1e-12);
        assert_eq!(p.break_in(0.5, 1.5), Some(1.0));
    }

    #[test]
    fn both_amplitudes_is_an_error_naming_the_term() {
        let err = Profile::new(&ProfileConfig {
            sine: vec![SineTerm {
                amplitude: Some(1.0),
                velocity_amplitude: Some(1.0),
                frequency: 1.0,
                phase: 0.0,
            }],
            ..ProfileConfig::default()
        })
        .unwrap_err();
        assert_eq!(err.key(), "plant.profile.sine.0");
    }
}
