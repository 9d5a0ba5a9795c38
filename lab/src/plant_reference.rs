//! The plant reference: without a second encoder, the reference position is a fixed-interval
//! smoother over channel 1's own stamps driven by the plant model with the recorded command.
//!
//! Measurements are per cycle: channel 1's position at each freeze time, interpolated
//! linearly between the stamped transitions around it (edge `e` at `e - 0.5` counts at its
//! stamp). The analog module's Van Loan discretisation ([`Plant::discretise`], with channel-1
//! counts in place of lines) and its forward / backward smoother ([`smooth`]) turn these into
//! smoothed positions and velocities per cycle; the reference at every transition's time is
//! the cubic Hermite interpolant of those states. With a small process noise `q` the smoother
//! follows the plant, not the stamps, so reading errors of the encoder stay in the residual.

use recording::Recording;

use crate::analog::{smooth, Plant};
use crate::LabError;

/// The smoothed reference points in time order: `(tick, position in channel-1 counts)`, at
/// every freeze and every channel-1 transition with a known position.
pub(crate) fn plant_points(rec: &Recording, plant: &Plant) -> Result<Vec<(u64, f64)>, LabError> {
    plant.check().map_err(|m| LabError::Config(format!("plant: {m}")))?;
    let stamps: Vec<(u64, f64)> =
        rec.edge_positions(1).iter().filter_map(|p| p.position.map(|x| (p.t, x))).collect();
    if stamps.len() < 2 || rec.cycles.len() < 3 {
        return Err(LabError::TooShort(
            "the plant reference needs at least 2 channel-1 transitions and 3 cycles".into(),
        ));
    }
    let ticks: Vec<u64> = rec.cycles.iter().map(|c| c.t).collect();
    let z = measurements(&ticks, &stamps);
    let cpr = rec.meta.ch1.counts_per_rev;
    let ts = 1.0 / rec.meta.servo_hz;
    let d = plant.discretise(ts, cpr);
    let command: Vec<f64> =
        rec.cycles.iter().map(|c| c.u.unwrap_or(0.0) * plant.current_per_volt).collect();
    let mut s = smooth(&d, &z, &command, plant.r);
    if plant.coulomb != 0.0 || plant.cogging.amplitude != 0.0 {
        // The known nonlinear torques as extra current from the previous pass (as calibrate).
        for _ in 0..2 {
            let current: Vec<f64> = (0..z.len())
                .map(|k| command[k] + plant.extra_current(s.velocity[k], s.position[k], cpr))
                .collect();
            s = smooth(&d, &z, &current, plant.r);
        }
    }
    let spt = ts * (ticks.len() - 1) as f64 / (ticks[ticks.len() - 1] - ticks[0]).max(1) as f64;
    let mut points: Vec<(u64, f64)> =
        ticks.iter().zip(&s.position).map(|(t, x)| (*t, *x)).collect();
    let mut k = 0usize;
    for &(t, _) in &stamps {
        if t < ticks[0] || t > ticks[ticks.len() - 1] {
            continue;
        }
        while k + 2 < ticks.len() && ticks[k + 1] < t {
            k += 1;
        }
        let h = (ticks[k + 1] - ticks[k]) as f64 * spt;
        let f = (t - ticks[k]) as f64 / (ticks[k + 1] - ticks[k]).max(1) as f64;
        let x = hermite(
            (s.position[k], s.velocity[k] * h),
            (s.position[k + 1], s.velocity[k + 1] * h),
            f,
        );
        points.push((t, x));
    }
    points.sort_by_key(|p| p.0);
    points.dedup_by_key(|p| p.0);
    Ok(points)
}

/// Channel 1's position at each freeze, linear between the stamps around it (extrapolated
/// from the first two and the last two stamps outside them: a held value would be an
/// outlier that a smoother trusting its plant carries far).
fn measurements(ticks: &[u64], stamps: &[(u64, f64)]) -> Vec<f64> {
    let mut i = 0usize;
    ticks
        .iter()
        .map(|&t| {
            while i + 2 < stamps.len() && stamps[i + 1].0 < t {
                i += 1;
            }
            let (a, b) = (stamps[i], stamps[i + 1]);
            let f = (t as f64 - a.0 as f64) / (b.0 - a.0).max(1) as f64;
            a.1 + f * (b.1 - a.1)
        })
        .collect()
}

/// Cubic Hermite interpolation at fraction `f` between `(x0, h·v0)` and `(x1, h·v1)`.
fn hermite((x0, m0): (f64, f64), (x1, m1): (f64, f64), f: f64) -> f64 {
    let (f2, f3) = (f * f, f * f * f);
    (2.0 * f3 - 3.0 * f2 + 1.0) * x0
        + (f3 - 2.0 * f2 + f) * m0
        + (-2.0 * f3 + 3.0 * f2) * x1
        + (f3 - f2) * m1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_a_cubic_path() {
        // x(s) = s³ over h = 2: x0 = 0, x1 = 8, v0 = 0, v1 = 12.
        let x = hermite((0.0, 0.0), (8.0, 24.0), 0.5);
        assert!((x - 1.0).abs() < 1e-12, "{x}");
    }

    #[test]
    fn measurements_interpolate_between_stamps() {
        let z = measurements(&[0, 5, 10, 30], &[(2, 0.5), (12, 1.5), (20, 2.5)]);
        assert_eq!(z, vec![0.3, 0.8, 1.3, 3.75]);
    }
}
