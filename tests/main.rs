//! The system tests: the real binaries together (`stampd`, `stampctl`, the C, C++ and
//! Python clients) and the data flow across crates (daemon → recording → lab). One test
//! binary with a module per subject, all on [`harness`]: `cargo test -p system-tests`.

mod harness;

mod c_api;
mod c_packaging;
mod client_daemon;
mod demo;
mod model;
mod output;
mod python;
mod recording_faults;
mod stampctl_latency;
mod stampctl_log;
mod stampctl_log_analog;
mod stampctl_log_scripted;
mod stampctl_pid_safe;
mod stampctl_pid_status;
mod stampctl_scope;
mod stampd_clients;
mod units;
