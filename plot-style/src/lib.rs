//! # plot-style: the look every plot of the workspace shares
//!
//! Every PNG the tools write (`stamp-lab`'s reports and plots, `stampd demo`'s traces,
//! `stampctl latency`'s histograms, the scope's snapshot) takes its colours, tick labels and
//! scales from here, so that they read alike:
//!
//! - [`palette`]: Okabe and Ito's colour-blind-safe colours, with the roles the plots give
//!   them ([`palette::BEFORE`] / [`palette::AFTER`], [`palette::FIT`] / [`palette::COUNT`])
//!   and [`palette::SERIES`] for categories;
//! - [`tick_label`] and [`log_tick_label`]: as many decimals as the tick spacing needs
//!   ("0.05", not "0.05000000001"; "2", not "2.0"), scientific notation only for very small
//!   or large values; [`tick_label_below`] leaves the ticks in a legend's headroom blank;
//! - [`log_mesh`]: the mesh of a log-log chart, labelled by [`log_tick_label`];
//! - [`legend`]: the legend box, where it stands and how it is framed;
//! - [`nice_ceil`] and [`symmetric_range`]: scales that end on round values and never
//!   blow noise up to fill the panel;
//! - [`PngFacts`]: what a written PNG holds (size, colours), for the tests that check a
//!   plot was drawn.
//!
//! ## Example
//! ```
//! use plot_style::{log_tick_label, nice_ceil, symmetric_range, tick_label};
//!
//! assert_eq!(tick_label(0.05000000001, 0.4), "0.05");
//! assert_eq!(tick_label(2.0, 10.0), "2");
//! assert_eq!(tick_label(-0.00015, 0.0003), "-1.5e-4");
//! assert_eq!(log_tick_label(0.001), "0.001");
//! assert_eq!(log_tick_label(1e-5), "1e-5");
//! assert_eq!(nice_ceil(392.0), 400.0);
//! // Residuals of 1e-4 counts, with a floor of 0.01 counts: drawn flat, as the noise they are.
//! assert_eq!(symmetric_range([1e-4, -2e-4].into_iter(), 0.01), (-0.01, 0.01));
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod inspect;
mod legend;
mod log_axes;
pub mod palette;
mod ticks;

pub use inspect::{PngError, PngFacts};
pub use legend::legend;
pub use log_axes::log_mesh;
pub use ticks::{log_tick_label, nice_ceil, symmetric_range, tick_label, tick_label_below};
