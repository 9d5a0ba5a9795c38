//! Signals: SIGTERM and SIGINT set the flag the loop checks every cycle; the loop then sets
//! the DAC to 0 V before the process exits. The process's signal disposition is the
//! binary's choice, so this lives here and not in the library ([`daemon::run`] takes the
//! flag).

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_sig: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP.store(true, Ordering::SeqCst);
}

/// Installs the SIGTERM and SIGINT handlers and returns the flag they set.
pub fn install_stop_handlers() -> Result<&'static AtomicBool, std::io::Error> {
    for sig in [libc::SIGTERM, libc::SIGINT] {
        // SAFETY: a zeroed sigaction with a handler that only stores an atomic; no
        // SA_RESTART, so blocking calls return EINTR and the loop sees the flag.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(sig, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(&STOP)
}
