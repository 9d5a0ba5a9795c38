//! Real-time set-up of the loop thread: SCHED_FIFO, CPU affinity, `mlockall`, a
//! prefaulted stack. Without the rights the daemon runs best effort and says so (once);
//! [`RealtimeSection::require`](crate::config::RealtimeSection::require) turns that into an
//! error.

use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadPriorityValue, ThreadSchedulePolicy,
};

use crate::config::RealtimeSection;

/// What the set-up obtained, and what it did not (one message per failed step).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RealtimeReport {
    /// SCHED_FIFO at the configured priority.
    pub fifo: bool,
    /// Memory locked.
    pub memory_locked: bool,
    /// Pinned to the configured CPU.
    pub pinned: bool,
    /// Why a step failed (empty when all succeeded or real time was disabled).
    pub problems: Vec<String>,
}

impl RealtimeReport {
    /// Whether everything asked for was obtained.
    pub fn obtained(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Real-time scheduling was required but not obtained.
#[derive(Debug, thiserror::Error)]
#[error("real-time scheduling required (--require-rt / realtime.require) but not obtained: {}", .0.join("; "))]
pub struct RealtimeRequired(pub Vec<String>);

/// Sets up the calling thread as configured; call it on the loop thread before the loop.
pub fn setup_current_thread(rt: &RealtimeSection) -> RealtimeReport {
    let mut report = RealtimeReport::default();
    if !rt.enabled {
        report.problems.push("real time disabled in the configuration".into());
        return report;
    }
    match set_fifo(rt.priority) {
        Ok(()) => report.fifo = true,
        Err(e) => report.problems.push(format!(
            "SCHED_FIFO priority {}: {e} (needs CAP_SYS_NICE or LimitRTPRIO)",
            rt.priority
        )),
    }
    if rt.cpu >= 0 {
        match pin_to_cpu(rt.cpu as usize) {
            Ok(()) => report.pinned = true,
            Err(e) => report.problems.push(format!("CPU affinity {}: {e}", rt.cpu)),
        }
    }
    if rt.lock_memory {
        match lock_memory() {
            Ok(()) => report.memory_locked = true,
            Err(e) => report
                .problems
                .push(format!("mlockall: {e} (needs CAP_IPC_LOCK or LimitMEMLOCK=infinity)")),
        }
    }
    prefault_stack(rt.prefault_stack_kib as usize * 1024);
    report
}

/// The SCHED_FIFO priority of the daemon's relay thread (`stampd-relay`, which republishes
/// the estimates to the clients other than the controller and signals them): one below the
/// loop's; `None` when real time is
/// disabled, or the loop runs at priority 1 (there is none below it: the waker is then made
/// an ordinary thread, which a FIFO loop always preempts).
pub fn waker_priority(rt: &RealtimeSection) -> Option<u8> {
    rt.enabled.then(|| rt.priority.saturating_sub(1)).filter(|p| *p >= 1)
}

/// What the waker thread runs first ([`ipc::WakerSetup`]): SCHED_FIFO at
/// [`waker_priority`] and the loop's CPU (`cpu`, or `relay_cpu` when set), so it runs when
/// the loop blocks and never delays the loop's wake-up. Best effort, like the loop's set-up:
/// without the rights the thread keeps what it inherited (the loop's report says so).
pub fn waker_thread_setup(rt: &RealtimeSection) -> ipc::WakerSetup {
    let cpu = if rt.relay_cpu >= 0 { rt.relay_cpu } else { rt.cpu };
    let (priority, enabled) = (waker_priority(rt), rt.enabled);
    Box::new(move || {
        match priority {
            Some(p) => {
                let _ = set_fifo(p);
            }
            // The waker inherits the loop thread's policy (the ports are opened there): with
            // the loop at FIFO 1 it goes back to an ordinary thread, below the loop.
            None if enabled => {
                let _ = set_ordinary();
            }
            None => {}
        }
        // Placed whatever its priority: pinning needs no rights. The start's preflight has
        // checked both CPUs against the process's affinity, so this fails only if that
        // changed since.
        if enabled && cpu >= 0 {
            let _ = pin_to_cpu(cpu as usize);
        }
    })
}

/// The calling thread back to SCHED_OTHER (always permitted: it lowers the priority).
fn set_ordinary() -> Result<(), std::io::Error> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param for SCHED_OTHER.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// The report of a thread that did not ask for real time, and why.
pub fn not_requested(why: &str) -> RealtimeReport {
    RealtimeReport { problems: vec![why.to_string()], ..RealtimeReport::default() }
}

/// Checks a report against `require`.
pub fn check(report: &RealtimeReport, require: bool) -> Result<(), RealtimeRequired> {
    if require && !report.obtained() {
        return Err(RealtimeRequired(report.problems.clone()));
    }
    Ok(())
}

fn set_fifo(priority: u8) -> Result<(), String> {
    let value = ThreadPriorityValue::try_from(priority)?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| format!("{e:?}"))
}

fn pin_to_cpu(cpu: usize) -> Result<(), std::io::Error> {
    // CPU_SET panics beyond the set's size.
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("CPU {cpu} is beyond the {} an affinity set holds", libc::CPU_SETSIZE),
        ));
    }
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes within it.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

fn lock_memory() -> Result<(), std::io::Error> {
    // SAFETY: plain syscall with flags.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Touches `bytes` of stack so the loop never page-faults on it.
#[inline(never)]
fn prefault_stack(bytes: usize) {
    const CHUNK: usize = 16 * 1024;
    fn touch(left: usize) {
        let mut buf = [0u8; CHUNK];
        std::hint::black_box(&mut buf);
        if left > CHUNK {
            touch(left - CHUNK);
        }
    }
    if bytes > 0 {
        touch(bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disabled_real_time_is_reported_and_required_fails() {
        let rt = RealtimeSection { enabled: false, ..RealtimeSection::default() };
        let report = setup_current_thread(&rt);
        assert!(!report.obtained());
        assert!(!report.fifo);
        assert!(check(&report, false).is_ok());
        let err = check(&report, true).unwrap_err().to_string();
        assert!(err.contains("required"), "{err}");
    }

    #[test]
    fn the_waker_runs_one_priority_below_the_loop_and_not_without_real_time() {
        let rt = RealtimeSection::default();
        assert_eq!(waker_priority(&rt), Some(79));
        assert_eq!(waker_priority(&RealtimeSection { priority: 2, ..rt }), Some(1));
        // Never at the loop's own priority: FIFO does not preempt an equal one.
        assert_eq!(waker_priority(&RealtimeSection { priority: 1, ..rt }), None);
        assert_eq!(waker_priority(&RealtimeSection { enabled: false, ..rt }), None);
    }

    /// With the loop at priority 1 the waker's setup leaves it SCHED_OTHER (without the
    /// rights to real time the thread is SCHED_OTHER before it too).
    #[test]
    fn a_waker_below_a_priority_1_loop_is_an_ordinary_thread() {
        let rt = RealtimeSection { priority: 1, ..RealtimeSection::default() };
        let setup = waker_thread_setup(&rt);
        let policy = std::thread::spawn(move || {
            let _ = set_fifo(1);
            setup();
            // SAFETY: pid 0 is the calling thread.
            unsafe { libc::sched_getscheduler(0) }
        })
        .join()
        .unwrap();
        assert_eq!(policy, libc::SCHED_OTHER);
    }

    /// The thread's policy, priority and whether CPU 0 is its only CPU.
    fn scheduling_of_this_thread() -> (i32, i32, bool) {
        // SAFETY: reads of the calling thread's (pid 0) scheduling into locals.
        unsafe {
            let mut param = libc::sched_param { sched_priority: 0 };
            libc::sched_getparam(0, &mut param);
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
            let only_0 = libc::CPU_ISSET(0, &set) && libc::CPU_COUNT(&set) == 1;
            (libc::sched_getscheduler(0), param.sched_priority, only_0)
        }
    }

    /// The scheduling of a new thread once it has run `setup`, as the relay thread does.
    fn scheduling_after(setup: ipc::WakerSetup) -> (i32, i32, bool) {
        std::thread::spawn(move || {
            setup();
            scheduling_of_this_thread()
        })
        .join()
        .unwrap()
    }

    #[test]
    fn the_waker_setup_sets_fifo_and_the_loops_cpu_on_its_thread_where_permitted() {
        let permitted = std::thread::spawn(|| set_fifo(1).is_ok()).join().unwrap();
        let rt = RealtimeSection { priority: 3, cpu: 0, ..RealtimeSection::default() };
        let setup = waker_thread_setup(&rt);
        let (policy, priority, only_0) = scheduling_after(setup);
        if permitted {
            assert_eq!((policy, priority, only_0), (libc::SCHED_FIFO, 2, true));
        } else {
            assert_ne!(policy, libc::SCHED_FIFO);
        }
        // Real time off: the thread keeps what it inherited.
        let off = waker_thread_setup(&RealtimeSection { enabled: false, ..rt });
        let inherited = scheduling_of_this_thread();
        assert_eq!(scheduling_after(off), inherited);
    }

    /// `relay_cpu` puts the relay on a CPU of its own, whatever the loop's `cpu` and at
    /// every priority (at 1 the relay is an ordinary thread, still placed).
    #[test]
    fn the_relay_cpu_pins_the_waker_apart_from_the_loop() {
        let (_, _, inherited_only_0) = scheduling_of_this_thread();
        if inherited_only_0 {
            eprintln!("skipped: this process may run on CPU 0 only, so a pin cannot be seen");
            return;
        }
        let permitted = std::thread::spawn(|| set_fifo(1).is_ok()).join().unwrap();
        let rt =
            RealtimeSection { priority: 3, cpu: 1, relay_cpu: 0, ..RealtimeSection::default() };
        let (policy, priority, only_0) = scheduling_after(waker_thread_setup(&rt));
        // Pinning needs no rights; the priority does.
        assert!(only_0, "the relay is not pinned to relay_cpu 0");
        if permitted {
            assert_eq!((policy, priority), (libc::SCHED_FIFO, 2));
        }
        let lowest = RealtimeSection { priority: 1, ..rt };
        let (policy, _, only_0) = scheduling_after(waker_thread_setup(&lowest));
        assert!(only_0, "at priority 1 the relay is not pinned to relay_cpu 0");
        assert_ne!(policy, libc::SCHED_FIFO);
    }

    #[test]
    fn an_impossible_cpu_is_a_problem_not_a_crash() {
        let rt = RealtimeSection {
            cpu: 1000,
            lock_memory: false,
            priority: 1,
            ..RealtimeSection::default()
        };
        let report = setup_current_thread(&rt);
        assert!(!report.pinned);
        assert!(report.problems.iter().any(|p| p.contains("CPU affinity 1000")));
        let report = setup_current_thread(&RealtimeSection { cpu: 4096, ..rt });
        assert!(!report.pinned);
    }
}
