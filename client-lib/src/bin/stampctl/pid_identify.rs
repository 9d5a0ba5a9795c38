//! `stampctl pid` without gains: identify the plant from a short, bounded excitation and
//! derive gains that are stable on it.
//!
//! The excitation is a pulse pair: `+volts` for `phase`, `−volts` for `phase` (the plant
//! comes back towards rest), then `phase` at 0 V, stopped early at 0 V if the position moves
//! more than `max_counts`. The model is the motor's, a driven inertia with viscous damping
//! and the plant's own motion at the start:
//!
//! x(t) − x(0) = v₀·t + a·∬u − p·∫(x − x(0)),
//!
//! linear in (v₀, a, p), fitted by least squares. `u` is the voltage the daemon reports on
//! the DAC with the time it wrote it, so the loop's own delay is inside the data. A plant
//! whose motion the command does not explain (a prescribed motion, a disconnected
//! amplifier) is refused: the controller stops before it closes the loop.

use shm_schema::EstimateSample;

/// The excitation's bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Pulse amplitude, V.
    pub volts: f64,
    /// Length of each of the three phases, s.
    pub phase_s: f64,
    /// The excitation stops (0 V) when the position moved this far, counts.
    pub max_counts: f64,
}

impl Excitation {
    /// Checks the bounds against the output limit.
    pub fn validate(&self, limit: f64) -> anyhow::Result<()> {
        if !(self.volts.is_finite() && self.volts > 0.0 && self.volts <= limit) {
            anyhow::bail!(
                "--ident-volts: {} V must be > 0 and at most --limit ({limit} V)",
                self.volts
            );
        }
        if !(self.phase_s.is_finite() && self.phase_s > 0.0 && self.phase_s <= 1.0) {
            anyhow::bail!("--ident-ms: {} ms must be > 0 and at most 1000 ms", self.phase_s * 1e3);
        }
        if !(self.max_counts.is_finite() && self.max_counts > 0.0) {
            anyhow::bail!("--ident-max-counts: {} must be a number of counts > 0", self.max_counts);
        }
        Ok(())
    }

    /// The voltage at `t` s into the excitation, `None` once it is over.
    pub fn volts_at(&self, t: f64, stopped: bool) -> Option<f64> {
        let k = t / self.phase_s;
        if k >= 3.0 {
            None
        } else if stopped || k >= 2.0 {
            Some(0.0)
        } else if k >= 1.0 {
            Some(-self.volts)
        } else {
            Some(self.volts)
        }
    }
}

/// The identified plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    /// Acceleration per volt, counts/s² per V.
    pub gain: f64,
    /// Viscous pole, 1/s (≥ 0).
    pub pole: f64,
    /// Largest motion the command explains, counts.
    pub response_counts: f64,
    /// Residual of the fit, counts RMS.
    pub residual: f64,
    /// Residual without the command's term, counts RMS.
    pub residual_without_command: f64,
    /// Loop delay seen: estimate freeze to the DAC write of its answer, s (95th
    /// percentile).
    pub delay_s: f64,
    /// Spacing of the estimates answered, s (95th percentile: the servo period, or more
    /// when estimates were skipped).
    pub period_s: f64,
}

/// Why the plant cannot be controlled by derived gains.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// Too few samples.
    #[error("only {0} estimates during the excitation: too short to identify the plant (raise --ident-ms)")]
    TooFewSamples(usize),
    /// The command does not explain the motion.
    #[error(
        "the plant does not respond to the command: ±{volts} V for {ms:.0} ms moved it {moved:.2} counts, of which the command explains {explained:.2} (gain {gain:.3e} counts/s² per V); check the amplifier and the wiring, or raise --ident-volts"
    )]
    NoResponse {
        /// Excitation, V.
        volts: f64,
        /// Phase length, ms.
        ms: f64,
        /// Largest motion seen, counts.
        moved: f64,
        /// Largest motion explained by the command, counts.
        explained: f64,
        /// The fitted gain.
        gain: f64,
    },
    /// Positive volts move it backwards.
    #[error("the plant moves against the command (gain {0:.3e} counts/s² per V): the motor or encoder is wired reversed")]
    Reversed(f64),
}

/// The samples of an excitation, in order (the voltage on the DAC at each freeze, with the
/// time it was written).
pub fn identify(samples: &[EstimateSample], ex: &Excitation) -> Result<Plant, IdentifyError> {
    if samples.len() < 10 {
        return Err(IdentifyError::TooFewSamples(samples.len()));
    }
    let t0 = samples[0].freeze_ns;
    let x0 = samples[0].position;
    let secs = |ns: u64| ns.saturating_sub(t0) as f64 * 1e-9;
    let u2 = double_integral(samples, secs);
    // Regressors: t, ∬u, −∫(x − x0) (trapezoid).
    let mut rows = Vec::with_capacity(samples.len());
    let mut ix = 0.0;
    let mut prev = (0.0, 0.0);
    for (s, u2) in samples.iter().zip(&u2) {
        let t = secs(s.freeze_ns);
        let dx = s.position - x0;
        ix += 0.5 * (dx + prev.1) * (t - prev.0);
        prev = (t, dx);
        rows.push(([t, *u2, -ix], dx));
    }
    let full = least_squares(&rows);
    let without: Vec<_> = rows.iter().map(|(r, y)| ([r[0], 0.0, r[2]], *y)).collect();
    let reduced = least_squares(&without);
    let [_, gain, pole] = full.coef;
    let explained = u2.iter().map(|u| (gain * u).abs()).fold(0.0, f64::max);
    let moved = rows.iter().map(|(_, y)| y.abs()).fold(0.0, f64::max);
    // The command must explain a clear motion, and most of what the model without it
    // leaves over.
    let responds =
        explained >= 1.0 && explained >= 0.5 * moved && reduced.rms >= 2.0 * full.rms.max(0.05);
    if !responds || !gain.is_finite() {
        return Err(IdentifyError::NoResponse {
            volts: ex.volts,
            ms: ex.phase_s * 1e3,
            moved,
            explained,
            gain,
        });
    }
    if gain < 0.0 {
        return Err(IdentifyError::Reversed(gain));
    }
    let (delay_s, period_s) = timing(samples);
    Ok(Plant {
        gain,
        pole: pole.max(0.0),
        response_counts: explained,
        residual: full.rms,
        residual_without_command: reduced.rms,
        delay_s,
        period_s,
    })
}

/// ∬u at each freeze: the DAC is piecewise constant, changing at each `command_ns`.
fn double_integral(samples: &[EstimateSample], secs: impl Fn(u64) -> f64) -> Vec<f64> {
    let mut events: Vec<(f64, f64)> = Vec::with_capacity(samples.len());
    for s in samples {
        let at = if s.command_ns != 0 { s.command_ns } else { s.freeze_ns };
        if events.last().is_none_or(|(t, _)| secs(at) > *t) {
            events.push((secs(at), s.command_volts));
        }
    }
    let (mut t, mut u, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
    let mut next = 0;
    let advance = |to: f64, u: f64, t: &mut f64, u1: &mut f64, u2: &mut f64| {
        let dt = (to - *t).max(0.0);
        *u2 += *u1 * dt + 0.5 * u * dt * dt;
        *u1 += u * dt;
        *t = to;
    };
    let mut out = Vec::with_capacity(samples.len());
    for s in samples {
        let at = secs(s.freeze_ns);
        while next < events.len() && events[next].0 <= at {
            advance(events[next].0, u, &mut t, &mut u1, &mut u2);
            u = events[next].1;
            next += 1;
        }
        advance(at, u, &mut t, &mut u1, &mut u2);
        out.push(u2);
    }
    out
}

/// The loop's timing as this controller saw it, at the 95th percentile (a design for the
/// typical delay would be too fast for the slow cycles): the delay from an estimate's freeze
/// to the DAC write of its answer, and the spacing of the estimates it answered (longer than
/// the servo period when it skipped some).
fn timing(samples: &[EstimateSample]) -> (f64, f64) {
    let mut delays: Vec<f64> = Vec::with_capacity(samples.len());
    let mut spacings: Vec<f64> = Vec::with_capacity(samples.len());
    for w in samples.windows(2) {
        spacings.push(w[1].freeze_ns.saturating_sub(w[0].freeze_ns) as f64 * 1e-9);
        // Sample k + 1 reports the DAC write of the answer to k.
        if w[1].command_cycle == w[0].cycle && w[1].command_ns >= w[0].freeze_ns {
            delays.push((w[1].command_ns - w[0].freeze_ns) as f64 * 1e-9);
        }
    }
    let period = percentile(&mut spacings, 0.95);
    let delay = if delays.is_empty() { period } else { percentile(&mut delays, 0.95) };
    (delay, period)
}

/// The `q` quantile of `v` (sorted here), 0 when empty.
fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[k]
}

struct Fit {
    coef: [f64; 3],
    rms: f64,
}

/// Least squares by the normal equations (3 unknowns, regularised against an all-zero
/// column).
fn least_squares(rows: &[([f64; 3], f64)]) -> Fit {
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (r, y) in rows {
        for i in 0..3 {
            b[i] += r[i] * y;
            for j in 0..3 {
                a[i][j] += r[i] * r[j];
            }
        }
    }
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += 1e-12 * (1.0 + row[i]);
    }
    let coef = solve3(a, b).unwrap_or([0.0; 3]);
    let sse: f64 = rows
        .iter()
        .map(|(r, y)| {
            let e = y - (coef[0] * r[0] + coef[1] * r[1] + coef[2] * r[2]);
            e * e
        })
        .sum();
    Fit { coef, rms: (sse / rows.len().max(1) as f64).sqrt() }
}

/// Gaussian elimination with partial pivoting.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c];
        for r in c + 1..3 {
            let f = a[r][c] / pivot[c];
            for (x, p) in a[r].iter_mut().zip(pivot).skip(c) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        let s: f64 = (r + 1..3).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Gains for a position loop on `plant`: PD with a slow integrator, the closed loop's
/// natural frequency chosen so that the loop's delay (freeze to DAC, plus half a period
/// for the hold) costs about 7° of phase at crossover, critically damped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    /// Proportional gain, V per count.
    pub kp: f64,
    /// Integral gain, V per count·s.
    pub ki: f64,
    /// Derivative gain, V per count/s.
    pub kd: f64,
    /// The closed loop's natural frequency, rad/s.
    pub omega: f64,
    /// The delay designed for, s.
    pub delay_s: f64,
}

/// Crossover frequency × delay: the phase (rad) the delay may cost.
const DELAY_PHASE: f64 = 0.12;
/// A critically damped PD loop on a double integrator crosses over at 2.06 ωn.
const CROSSOVER_PER_OMEGA: f64 = 2.058;
/// The integrator's corner below ωn.
const INTEGRAL_RATIO: f64 = 10.0;

/// The design for `plant`.
pub fn design(plant: &Plant) -> Design {
    let delay_s = plant.delay_s + 0.5 * plant.period_s;
    let omega = DELAY_PHASE / (CROSSOVER_PER_OMEGA * delay_s.max(1e-6));
    let kp = omega * omega / plant.gain;
    let kd = ((2.0 * omega - plant.pole) / plant.gain).max(0.0);
    Design { kp, ki: kp * omega / INTEGRAL_RATIO, kd, omega, delay_s }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EX: Excitation = Excitation { volts: 0.1, phase_s: 0.02, max_counts: 200.0 };

    /// A simulated inertia x'' = a u − p x' at 1 kHz, next-cycle command (written at each
    /// freeze), plus a prescribed velocity `v0`.
    fn run(a: f64, p: f64, v0: f64) -> Vec<EstimateSample> {
        let dt = 1e-3;
        let (mut x, mut v): (f64, f64) = (0.0, v0);
        let mut out = Vec::new();
        for k in 0..60u64 {
            let t = k as f64 * dt;
            let u = EX.volts_at(t, false).unwrap_or(0.0);
            out.push(EstimateSample {
                cycle: k,
                freeze_ns: k * 1_000_000,
                position: x.round(),
                command_volts: u,
                command_cycle: k.wrapping_sub(1),
                command_ns: k * 1_000_000,
                ..EstimateSample::default()
            });
            // Exact over the step with u constant (fine steps).
            for _ in 0..100 {
                let h = dt / 100.0;
                v += (a * u - p * (v - v0)) * h;
                x += v * h;
            }
        }
        out
    }

    #[test]
    fn identifies_an_inertia_and_designs_a_stable_loop() {
        let plant = identify(&run(6.4e5, 0.2, 0.0), &EX).unwrap();
        assert!((plant.gain / 6.4e5 - 1.0).abs() < 0.05, "{plant:?}");
        let d = design(&plant);
        assert!(d.kp > 0.0 && d.kd > 0.0 && d.ki > 0.0, "{d:?}");
        // 1 ms delay plus half a period: about 39 rad/s.
        assert!((d.omega - 38.9).abs() < 3.0, "{d:?}");
    }

    #[test]
    fn a_prescribed_motion_is_refused() {
        let e = identify(&run(0.0, 0.0, 700.0), &EX).unwrap_err();
        assert!(matches!(e, IdentifyError::NoResponse { .. }), "{e}");
        assert!(e.to_string().contains("does not respond"), "{e}");
    }

    #[test]
    fn a_reversed_plant_is_refused() {
        let e = identify(&run(-6.4e5, 0.2, 0.0), &EX).unwrap_err();
        assert!(matches!(e, IdentifyError::Reversed(_)), "{e}");
    }

    #[test]
    fn the_excitation_is_a_bounded_pulse_pair() {
        assert_eq!(EX.volts_at(0.0, false), Some(0.1));
        assert_eq!(EX.volts_at(0.025, false), Some(-0.1));
        assert_eq!(EX.volts_at(0.045, false), Some(0.0));
        assert_eq!(EX.volts_at(0.005, true), Some(0.0));
        assert_eq!(EX.volts_at(0.06, false), None);
        assert!(EX.validate(5.0).is_ok());
        assert!(Excitation { volts: 6.0, ..EX }.validate(5.0).is_err());
    }
}
