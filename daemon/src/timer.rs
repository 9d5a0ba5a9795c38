//! Where the loop's time comes from: `CLOCK_MONOTONIC` with absolute sleeps, or a virtual
//! clock that jumps to each deadline.

/// The loop's clock and its way of waiting for a deadline.
pub trait Timer {
    /// Now, ns on this timer's clock.
    fn now_ns(&self) -> u64;
    /// Waits until `deadline_ns` (returns at once when it has passed) and returns the
    /// wake-up time.
    fn wait_until(&mut self, deadline_ns: u64) -> u64;
    /// A short pause inside a busy wait that ends by `until_ns` (the same-cycle command's
    /// wait): a spin-loop hint in real time; virtual time jumps to `until_ns`, since nothing
    /// else can happen meanwhile on a virtual clock.
    fn pause(&mut self, until_ns: u64) {
        let _ = until_ns;
        std::hint::spin_loop();
    }
}

/// `CLOCK_MONOTONIC` now, ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// The step of [`MonotonicTimer`]'s pause in the same-cycle command wait, ns.
pub const PAUSE_NS: u64 = 10_000;

/// Real time: `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` to the deadline (minus the
/// spin), then a busy-wait for the last `spin_ns`.
#[derive(Clone, Copy, Debug, Default)]
pub struct MonotonicTimer {
    spin_ns: u64,
}

impl MonotonicTimer {
    /// A timer that busy-waits the last `spin_ns` before each deadline.
    pub fn new(spin_ns: u64) -> Self {
        MonotonicTimer { spin_ns }
    }
}

fn sleep_until_abs(t_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (t_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (t_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is valid; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        // Interrupted by a signal: sleep on to the same absolute time.
        if rc != libc::EINTR {
            return;
        }
    }
}

impl Timer for MonotonicTimer {
    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }

    /// Sleeps a short step (at most `PAUSE_NS`, 10 µs) instead of spinning: the controller the
    /// loop waits for may share this CPU, and a SCHED_FIFO loop spinning would keep it from
    /// running until the command deadline. With a spin (`loop.spin_us > 0`: the loop has a
    /// CPU to itself) it spins instead: a sleep of 10 µs wakes tens of microseconds late on
    /// a virtual machine, longer than a 10 kHz loop's command deadline.
    fn pause(&mut self, until_ns: u64) {
        if self.spin_ns > 0 {
            std::hint::spin_loop();
            return;
        }
        let now = monotonic_ns();
        if now < until_ns {
            sleep_until_abs(until_ns.min(now + PAUSE_NS));
        }
    }

    fn wait_until(&mut self, deadline_ns: u64) -> u64 {
        let sleep_to = deadline_ns.saturating_sub(self.spin_ns);
        if monotonic_ns() < sleep_to {
            sleep_until_abs(sleep_to);
        }
        loop {
            let now = monotonic_ns();
            if now >= deadline_ns {
                return now;
            }
            std::hint::spin_loop();
        }
    }
}

/// Virtual time: waiting jumps to the deadline at once, and nothing takes time.
#[derive(Clone, Copy, Debug, Default)]
pub struct VirtualTimer {
    now_ns: u64,
}

impl VirtualTimer {
    /// A virtual clock at 0 ns.
    pub fn new() -> Self {
        VirtualTimer::default()
    }
}

impl Timer for VirtualTimer {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }

    fn wait_until(&mut self, deadline_ns: u64) -> u64 {
        self.now_ns = self.now_ns.max(deadline_ns);
        self.now_ns
    }

    fn pause(&mut self, until_ns: u64) {
        self.now_ns = self.now_ns.max(until_ns);
    }
}
