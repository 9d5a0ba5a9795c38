//! The daemon's iceoryx2 layer. It lives in the `stampd-ipc` crate, shared with `client-lib`
//! (clients open the same services with the same settings); re-exported here so that the
//! daemon's code and tests keep their `daemon::ipc::…` paths.

pub use stampd_ipc::*;
