//! The numbers the estimator applies, derived from a model: the model's predictions negated.

/// What the estimator adds to channel-1 positions under a model, for one encoder
/// resolution. Plain numbers, so that this crate needs no estimator: the daemon and
/// stamp-lab copy them into `estimator::Corrections` (its setters take exactly these).
#[derive(Clone, Debug, PartialEq)]
pub struct CorrectionTerms {
    /// Counts per revolution the terms are for.
    pub counts_per_rev: u32,
    /// `edges[e]` is added to the position of edge `e` (between counts `e - 1` and `e`).
    pub edges: Vec<f64>,
    /// Seconds by which the stamps lag the reference (the estimate moves ahead by
    /// velocity × delay).
    pub delay_s: f64,
    /// Counts added per volt of command.
    pub per_volt: f64,
    /// Counts added per count/s² of acceleration.
    pub per_acceleration: f64,
    /// Counts added times the side of the play (±1).
    pub half_gap: f64,
    /// Counts added times the side of the motion (±1): play that follows the motion.
    pub half_gap_motion: f64,
    /// Added times the estimated position (and velocity): the encoders' ratio error.
    pub scale: f64,
    /// The stamp clock's error, ppm (positive: it runs fast).
    pub drift_ppm: f64,
}
