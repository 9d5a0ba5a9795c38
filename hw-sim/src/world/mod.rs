//! The physical world behind the device: motion (prescribed or driven dynamics), encoders
//! and their imperfections, and the exact time of every transition.

mod analog;
mod channel;
mod command;
mod config;
mod dynamics;
mod effects;
mod encoder;
mod error;
mod gaussian;
mod pending_queue;
mod profile;
mod speed_bound;
mod trajectory;
mod world_plant;

pub use analog::Analog;
pub use command::Command;
pub use config::{EncodersConfig, PlantConfig, PlantKind};
pub use dynamics::{Cogging, LoadConfig, MotorConfig, ShaftConfig};
pub use effects::{Eccentricity, Jitter, LineErrors, Quadrature};
pub use encoder::{EncoderConfig, Mount};
pub use error::WorldError;
pub use profile::{Chirp, ProfileConfig, SegmentConfig, SineTerm};
pub use speed_bound::{max_edge_rate, EdgeRate, MAX_EDGE_RATE_HZ};
pub use world_plant::{EdgeTruth, World, MIN_STEP_S};
