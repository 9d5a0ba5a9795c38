//! How a client waits for the next estimate.

/// How [`Client::wait`](crate::Client::wait) waits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WaitMode {
    /// Block on the daemon's estimate event (iceoryx2 event): no CPU while waiting, the
    /// kernel's wake-up latency on top.
    #[default]
    Event,
    /// Busy-poll the estimate service: the lowest latency, one core at 100 %.
    Spin,
}
