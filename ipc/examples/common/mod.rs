//! What the examples share: the command line, the clock, CPU pinning, an absolute sleep, the publisher's pace,
//! the two threads of a run, the subscriber's tally and its percentiles.

/// Reads the command line: `on(flag, value)` for each flag sets what it names, where
/// `value()` takes the next argument as a number ("FLAG needs a number" when it is not one).
pub fn parse_flags(
    mut on: impl FnMut(&str, &mut dyn FnMut() -> Result<u64, String>) -> Result<(), String>,
) -> Result<(), String> {
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next().and_then(|v| v.parse::<u64>().ok()).ok_or(format!("{flag} needs a number"))
        };
        on(&flag, &mut value)?;
    }
    Ok(())
}

/// `CLOCK_MONOTONIC` in ns.
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Pins the calling thread to `cpu`.
pub fn pin(cpu: usize) {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes within it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}

/// Sleeps until `deadline_ns` (`CLOCK_MONOTONIC`).
pub fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: a valid timespec; an absolute CLOCK_MONOTONIC sleep.
    unsafe {
        libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut())
    };
}

/// A publisher's pace: a sample every `period_ns` from 10 ms on, or, with a period of 0,
/// back to back, each sample once the subscriber has received the one before.
pub struct Pace {
    period_ns: u64,
    deadline_ns: u64,
}

impl Pace {
    /// Starts the clock: the first sample goes 10 ms from now (at a period of 0: at once).
    pub fn new(period_ns: u64) -> Pace {
        Pace { period_ns, deadline_ns: now_ns() + 10_000_000 }
    }

    /// Waits until sample `k` may go; `received` counts the samples the subscriber has.
    pub fn wait(&mut self, k: u64, received: &std::sync::atomic::AtomicU64) {
        if self.period_ns > 0 {
            sleep_until(self.deadline_ns);
            self.deadline_ns += self.period_ns;
        } else {
            while received.load(std::sync::atomic::Ordering::Acquire) < k {
                std::hint::spin_loop();
            }
        }
    }
}

/// The counters a run's publisher and subscriber share: samples received, and the
/// subscriber's readiness (what each example's states mean is its own).
pub type Shared = (std::sync::atomic::AtomicU64, std::sync::atomic::AtomicU8);

/// Runs `subscriber` on a thread of its own beside `publisher` on this one, sharing the
/// counters; returns the subscriber's one-way times, sorted. When the publisher fails, the
/// error returns at once and the subscriber, maybe waiting for it, ends with the process.
pub fn run_pair(
    publisher: impl FnOnce(&Shared) -> Result<(), Box<dyn std::error::Error>>,
    subscriber: impl FnOnce(&Shared) -> Result<Vec<u64>, String> + Send + 'static,
) -> Result<Vec<u64>, Box<dyn std::error::Error>> {
    let shared = std::sync::Arc::new(Shared::default());
    let theirs = std::sync::Arc::clone(&shared);
    let sub = std::thread::spawn(move || subscriber(&theirs));
    publisher(&shared)?;
    let mut one_way = sub.join().map_err(|_| "the subscriber panicked")??;
    one_way.sort_unstable();
    Ok(one_way)
}

/// "p50 .. ns, p99 .. ns, p99.9 .. ns, max .. ns" of sorted times (none: "no samples").
pub fn percentiles(sorted: &[u64]) -> String {
    let Some(&max) = sorted.last() else { return "no samples".into() };
    let q = |p: f64| sorted[((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1];
    format!("p50 {} ns, p99 {} ns, p99.9 {} ns, max {max} ns", q(0.5), q(0.99), q(0.999))
}

/// What a run's subscriber measured: the one-way time of each sample it received, ns, and
/// the newest sample's sequence.
pub struct OneWay {
    /// One-way times, in the order received.
    pub times: Vec<u64>,
    /// The newest sequence received.
    pub newest: Option<u64>,
    last: u64,
}

impl OneWay {
    /// A tally for a run of `samples` (at least 1) samples, sequences `0..samples`.
    pub fn new(samples: usize) -> OneWay {
        OneWay { times: Vec::with_capacity(samples), newest: None, last: samples as u64 - 1 }
    }

    /// Whether the run's last sample has come.
    pub fn done(&self) -> bool {
        self.newest == Some(self.last)
    }

    /// Notes the sample `sequence`, published at `publish_ns` and stamped at `now_ns`, and
    /// tells the publisher (`received`: the samples the subscriber has).
    pub fn note(
        &mut self,
        now_ns: u64,
        publish_ns: u64,
        sequence: u64,
        received: &std::sync::atomic::AtomicU64,
    ) {
        self.times.push(now_ns.saturating_sub(publish_ns));
        self.newest = Some(sequence);
        received.store(sequence + 1, std::sync::atomic::Ordering::Release);
    }
}

/// An error for a run of no samples (every run ends with its last sample).
pub fn at_least_one(samples: usize) -> Result<(), Box<dyn std::error::Error>> {
    if samples == 0 {
        return Err("--samples must be at least 1".into());
    }
    Ok(())
}
