//! The binary's own parts: `stampd demo` and its client processes.

pub mod clients;
pub mod demo;
