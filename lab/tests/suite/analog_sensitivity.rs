//! The sensitivity study (the seed's figures 5.9 to 5.11) runs, is exact at factor 1, grows
//! with the inertia error, and Van Loan's discretisation matches the closed form (eqs. 3-24, 3-25).

use crate::analog_common;

use analog_common::{record, Setup};
use lab::analog::{calibrate, verify, AnalogInput, Plant, TableConfig, SENSITIVITY_FACTORS};

#[test]
fn sensitivity_study_runs_and_grows_with_the_parameter_error() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record(&Setup::default(), dir.path(), "seed");
    let plant = Plant::default();
    let cfg = TableConfig::default();
    let input = AnalogInput::read(&rec, plant.current_per_volt).unwrap();
    let cal = calibrate(&input, &plant, &cfg).unwrap();
    let v = verify(&input, &plant, &cfg, &cal, true).unwrap();
    assert_eq!(v.sensitivity.len(), 3 * SENSITIVITY_FACTORS.len());
    let at = |p: &str, f: f64| {
        v.sensitivity.iter().find(|r| r.parameter == p && r.factor == f).unwrap().table_error
    };
    for p in ["j", "b_f", "k_t"] {
        // At factor 1 the table is the nominal one, so its error is the calibration's own.
        assert_eq!(at(p, 1.0), v.truth.as_ref().unwrap().table_error);
        eprintln!("{p}: {:?}", SENSITIVITY_FACTORS.map(|f| at(p, f)));
    }
    assert!(at("j", 2.0) > at("j", 1.0) && at("j", 0.5) > at("j", 1.0));
    assert!(at("k_t", 2.0) > at("k_t", 1.1));
}

#[test]
fn van_loan_matches_the_closed_form() {
    let p = Plant::default();
    let (ts, lines) = (1e-3, 1000);
    let d = p.discretise(ts, lines);
    let alpha = p.b_f * ts / p.j;
    let e = (-alpha).exp();
    let tau = p.j / p.b_f;
    let g = p.gain(lines);
    assert!((d.phi[(0, 1)] - tau * (1.0 - e)).abs() < 1e-15);
    assert!((d.phi[(1, 1)] - e).abs() < 1e-15);
    assert!((d.psi[1] - g * tau * (1.0 - e)).abs() < 1e-9 * g);
    assert!((d.psi[0] - g * tau * (ts - tau * (1.0 - e))).abs() < 1e-9 * g * ts * ts);
    // W by quadrature of ∫ e^{As} Γ q Γᵀ e^{Aᵀs} ds.
    let qc = p.q * (f64::from(lines) / std::f64::consts::TAU).powi(2);
    let m = 10_000;
    let mut w = [0.0; 3];
    for k in 0..m {
        let s = (k as f64 + 0.5) * ts / m as f64;
        let (g0, g1) = (tau * (1.0 - (-s / tau).exp()), (-s / tau).exp());
        let h = ts / m as f64 * qc;
        w[0] += g0 * g0 * h;
        w[1] += g0 * g1 * h;
        w[2] += g1 * g1 * h;
    }
    for (got, want) in [(d.w[(0, 0)], w[0]), (d.w[(0, 1)], w[1]), (d.w[(1, 1)], w[2])] {
        assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
    }
}
