//! The estimators the time-stamp fit is compared against, behind the same trait.

mod count;
mod finite_difference;
mod hostmot2;
mod inverse_time;
mod kalman;

pub use count::CountEstimator;
pub use finite_difference::FiniteDifference;
pub use hostmot2::Hostmot2;
pub use inverse_time::InverseTime;
pub use kalman::{KalmanConfig, KalmanEstimator};
