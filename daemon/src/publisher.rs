//! The loop's seam to the outside: publish samples, take commands.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use shm_schema::{Command, EstimateSample, RawSnapshot, Stats};

/// Why a publish failed. The loop counts these; it never blocks on them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PublishError {
    /// No sample slot was free (every loaned sample is held by slow subscribers).
    #[error("no free sample slot")]
    NoSlot,
    /// The transport failed.
    #[error("transport failed")]
    Transport,
}

/// Where the servo loop sends its samples and gets its commands. Implementations must not
/// allocate or block in these calls (except [`Publisher::wait_command`], which may wait up
/// to its timeout).
pub trait Publisher {
    /// Publishes one estimate and notifies waiting clients.
    fn publish_estimate(&mut self, sample: &EstimateSample) -> Result<(), PublishError>;
    /// Publishes one estimate after `finish` has filled in its last fields (the publish
    /// time), as late before the send as the transport allows; `sample` is left as sent.
    /// The default finishes, then publishes.
    fn publish_estimate_finished(
        &mut self,
        sample: &mut EstimateSample,
        finish: &mut dyn FnMut(&mut EstimateSample),
    ) -> Result<(), PublishError> {
        finish(sample);
        self.publish_estimate(sample)
    }
    /// Publishes one raw snapshot.
    fn publish_raw(&mut self, raw: &RawSnapshot) -> Result<(), PublishError>;
    /// Publishes statistics.
    fn publish_stats(&mut self, stats: &Stats) -> Result<(), PublishError>;
    /// The newest command received since the previous call, if any (older ones are dropped).
    fn take_latest_command(&mut self) -> Option<Command>;
    /// Whether a controller is attached (a command publisher exists).
    fn controller_attached(&self) -> bool;
    /// Estimate subscribers attached (for statistics; 0 when unknown).
    fn estimate_subscribers(&self) -> u32 {
        0
    }
    /// Estimates the clients behind the daemon's relay missed so far (for statistics; 0 when
    /// unknown or there is no relay).
    fn relay_lost(&self) -> u64 {
        0
    }
    /// Raw subscribers (loggers) attached (for statistics; 0 when unknown).
    fn raw_subscribers(&self) -> u32 {
        0
    }
    /// Waits until a command answering `cycle` (or a later one) arrives, at most `timeout`;
    /// the synchronous mode's lockstep. The default polls [`Publisher::take_latest_command`].
    fn wait_command(&mut self, cycle: u64, timeout: Duration) -> Option<Command> {
        let start = Instant::now();
        loop {
            if let Some(c) = self.take_latest_command() {
                if c.cycle_answered >= cycle {
                    return Some(c);
                }
            }
            if !self.controller_attached() || start.elapsed() >= timeout {
                return None;
            }
            std::thread::yield_now();
        }
    }
}

/// A controller inside the process, for tests and the in-memory publisher: given each
/// published estimate, it may answer with a command.
pub type Responder = Box<dyn FnMut(&EstimateSample) -> Option<Command> + Send>;

/// An in-memory [`Publisher`]: keeps the newest `capacity` samples of each kind in
/// preallocated rings (older ones are dropped and counted), and gets commands from an
/// optional in-process [`Responder`].
pub struct MemoryPublisher {
    estimates: VecDeque<EstimateSample>,
    raws: VecDeque<RawSnapshot>,
    stats: VecDeque<Stats>,
    capacity: usize,
    dropped: u64,
    responder: Option<Responder>,
    pending: Option<Command>,
    relay_lost: u64,
}

impl std::fmt::Debug for MemoryPublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MemoryPublisher")
            .field("estimates", &self.estimates.len())
            .field("capacity", &self.capacity)
            .field("dropped", &self.dropped)
            .field("responder", &self.responder.is_some())
            .finish()
    }
}

fn push_ring<T>(ring: &mut VecDeque<T>, capacity: usize, value: T) -> bool {
    let dropped = ring.len() == capacity;
    if dropped {
        ring.pop_front();
    }
    if capacity > 0 {
        ring.push_back(value);
    }
    dropped
}

impl MemoryPublisher {
    /// A publisher keeping the newest `capacity` samples of each kind, without a controller.
    pub fn new(capacity: usize) -> Self {
        MemoryPublisher {
            estimates: VecDeque::with_capacity(capacity),
            raws: VecDeque::with_capacity(capacity),
            stats: VecDeque::with_capacity(capacity),
            capacity,
            dropped: 0,
            responder: None,
            pending: None,
            relay_lost: 0,
        }
    }

    /// Attaches an in-process controller; builder style.
    pub fn with_responder(mut self, responder: Responder) -> Self {
        self.responder = Some(responder);
        self
    }

    /// The estimates kept, oldest first.
    pub fn estimates(&self) -> impl Iterator<Item = &EstimateSample> {
        self.estimates.iter()
    }

    /// The raw snapshots kept, oldest first.
    pub fn raws(&self) -> impl Iterator<Item = &RawSnapshot> {
        self.raws.iter()
    }

    /// The statistics kept, oldest first.
    pub fn stats(&self) -> impl Iterator<Item = &Stats> {
        self.stats.iter()
    }

    /// Samples dropped from the rings because they were full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Sets what [`Publisher::relay_lost`] reports (as if a relay had lost that many).
    pub fn set_relay_lost(&mut self, lost: u64) {
        self.relay_lost = lost;
    }

    /// Detaches the controller (as if it crashed).
    pub fn detach(&mut self) {
        self.responder = None;
        self.pending = None;
    }
}

impl Publisher for MemoryPublisher {
    fn publish_estimate(&mut self, sample: &EstimateSample) -> Result<(), PublishError> {
        if let Some(r) = self.responder.as_mut() {
            if let Some(c) = r(sample) {
                self.pending = Some(c);
            }
        }
        self.dropped += u64::from(push_ring(&mut self.estimates, self.capacity, *sample));
        Ok(())
    }

    fn publish_raw(&mut self, raw: &RawSnapshot) -> Result<(), PublishError> {
        self.dropped += u64::from(push_ring(&mut self.raws, self.capacity, *raw));
        Ok(())
    }

    fn publish_stats(&mut self, stats: &Stats) -> Result<(), PublishError> {
        self.dropped += u64::from(push_ring(&mut self.stats, self.capacity, *stats));
        Ok(())
    }

    fn take_latest_command(&mut self) -> Option<Command> {
        self.pending.take()
    }

    fn controller_attached(&self) -> bool {
        self.responder.is_some()
    }

    fn relay_lost(&self) -> u64 {
        self.relay_lost
    }
}
