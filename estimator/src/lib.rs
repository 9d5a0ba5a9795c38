//! # estimator
//!
//! The estimation core of stampd: from the time stamps of the last encoder transitions to
//! position, velocity and acceleration at the control sample. Pure, allocation-free and
//! bounded in work per call, so the daemon's servo loop and the offline tools run the same
//! code.
//!
//! ## The method
//! The device stores, for each of the last few transitions, the count after it and a time
//! stamp on its 50 ns clock. A transition's position is exact: count `c` is the cell centred
//! on `c`, so the transition into `c` from below lies at `c - 0.5` and from above at
//! `c + 0.5` ([`Stamp::position`], decoded in both directions and at reversals by
//! [`StampHistory`]). A least-squares polynomial of order `m` through the newest `n` stamps
//! ([`PolyFit`], in scaled local time so it stays exact after 10^6 s of device clock) is
//! extrapolated to the freeze time. Then [`TimeStampEstimator`] keeps it honest: never
//! outside the current count's cell, no faster than the time since the last transition
//! allows (velocity decays to zero at standstill), and at the middle of what the
//! prediction's measured uncertainty leaves possible in the cell.
//!
//! By default ([`FitConfig::default`]) the order (1–3) and window (2–32 stamps) are chosen
//! each cycle. The position comes from the candidate whose fit through the older stamps
//! best foresaw each new one (a one-step-ahead prediction error, the extrapolation the
//! servo loop needs, noise and bias together). The velocity comes from the candidate with
//! the least estimated slope risk: its variance for the edge noise (estimated online from
//! the fit residuals) plus its square bias, estimated by how far one order more through
//! the same window moves the slope. Without edge noise that picks short windows, as the
//! seed thesis found best (order 2 through 3); with it, long ones, as Merry et al. (2010)
//! lengthen the observation interval to cut velocity noise. The published position is
//! the posterior mean of the position given the chosen fit's prediction, with the
//! standard deviation the estimator knows each cycle (the edge noise through the fit's
//! leverage at the freeze, plus its model error from the next order and the recent
//! misses: [`TimeStampEstimator::prediction_spread`]), and the count's cell with noisy
//! edges; held where the chance of being more than 0.05 counts worse than the count is at
//! most 0.1 % under that posterior. [`FitConfig::fixed`] keeps one setting. The guarantees, checked as properties on random noisy trajectories: the
//! position is never more than half a count worse than the count (reversals and rest
//! included), and on smooth motion that does not reverse, with edges jittered by σ counts
//! rms, its error stays within half a count plus 6σ. Measured against every fixed
//! setting (within 15 % of the best one of each row of the study, position and velocity):
//! docs/thesis-study.md.
//!
//! The baselines implement the same [`PositionEstimator`] trait, for comparison everywhere:
//! [`CountEstimator`], [`FiniteDifference`], [`InverseTime`], [`Hostmot2`] and
//! [`KalmanEstimator`].
//!
//! Raw device registers (32-bit counts, 50-bit stamps, five deep) are turned into new
//! transitions by [`RegisterDecoder`].
//!
//! ## Analog encoders
//! [`AnalogInterpolator`] interpolates between the lines of an analog sin/cos encoder (the
//! second seed thesis): `τa = atan2(a, b) / 2π` of the normalised ADC samples, unwrapped with
//! the thresholded digital count ([`merge_with_count`], eq. 4-1 for any counter alignment),
//! corrected by a [`CalibrationTable`] `ε(τa)`; bad samples (saturated, a dead channel, zero
//! radius) are flagged ([`AnalogFlags`]), never passed off as a position.
//!
//! ```
//! use estimator::{AnalogConfig, AnalogFlags, AnalogInterpolator, CalibrationTable};
//!
//! let mut interp = AnalogInterpolator::new(AnalogConfig::default(), CalibrationTable::none())?;
//! // 12.3 lines: τ = 0.3 (second quadrant, count 4·12 + 1), signals of 1800 codes about 2048.
//! let tau = 0.3 * std::f64::consts::TAU;
//! let adc = [(2048.0 + 1800.0 * tau.sin()).round() as u16, (2048.0 + 1800.0 * tau.cos()).round() as u16];
//! let e = interp.update(adc, 49);
//! assert!((e.position - 12.3).abs() < 1e-3);
//! assert_eq!(e.flags, AnalogFlags::UNCALIBRATED);
//! // The signals at the centre: no angle, flagged, the digital position instead.
//! let e = interp.update([2048, 2048], 49);
//! assert!(e.flags.contains(AnalogFlags::ZERO_RADIUS | AnalogFlags::INVALID));
//! assert_eq!(e.position, 12.375);
//! # Ok::<(), estimator::EstimatorError>(())
//! ```
//!
//! ## Example
//! ```
//! use estimator::{FitConfig, PositionEstimator, Sample, TimeStampEstimator, Transition};
//!
//! // The adaptive default (orders 1-3, up to the 32 stamps kept), 20 MHz stamp clock.
//! let mut fit: TimeStampEstimator = TimeStampEstimator::new(FitConfig::default())?;
//! // The shaft moves up at 10,000 counts/s: a transition every 2000 ticks.
//! for k in 0..5u64 {
//!     fit.push(Transition { t: 1_000_000 + 2000 * k, count: k as i64 + 1 })?;
//! }
//! // Freeze 500 ticks after the last transition, into count 5 at position 4.5.
//! let e = fit.estimate(Sample { t: 1_008_500, count: 5, horizon: 0 });
//! assert!((e.position - 4.75).abs() < 1e-9);
//! assert!((e.velocity - 10_000.0).abs() < 1e-6);
//! # Ok::<(), estimator::EstimatorError>(())
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod analog;
mod baselines;
mod cell_guard;
mod cell_posterior;
mod corrections;
mod error;
mod estimate;
mod fit_config;
mod flags;
mod history;
mod moments;
mod poly_fit;
mod position_estimator;
mod register_decoder;
mod selector;
mod taylor_bias;
mod time_stamp_estimator;
mod transition;
mod trigger_mode;
mod unwrap;
mod windows;

pub use analog::{
    digital_lines, lines_to_counts, merge_with_count, rough_tau, AnalogConfig, AnalogEstimate,
    AnalogFlags, AnalogInterpolator, CalibrationTable, DEFAULT_ADC_MAX, MAX_CALIBRATION_POINTS,
};
pub use baselines::{
    CountEstimator, FiniteDifference, Hostmot2, InverseTime, KalmanConfig, KalmanEstimator,
};
pub use corrections::{CellMap, Corrections, Operating};
pub use error::EstimatorError;
pub use estimate::{Estimate, Quality, Sample};
pub use fit_config::{FitConfig, DEFAULT_CLOCK_HZ};
pub use flags::Flags;
pub use history::{PushOutcome, StampHistory, MAX_STAMPS};
pub use poly_fit::{PolyFit, PolyValue, MAX_ORDER};
pub use position_estimator::PositionEstimator;
pub use register_decoder::{Decoded, RawPair, RegisterDecoder, REGISTER_DEPTH};
pub use time_stamp_estimator::TimeStampEstimator;
pub use transition::{Direction, Stamp, Transition};
pub use trigger_mode::TriggerMode;
pub use unwrap::{CountUnwrapper, TickUnwrapper, Unwrapper};
