//! iceoryx2's log through this binary's tracing subscriber. iceoryx2's own console logger
//! colours its lines whatever NO_COLOR says and writes around the subscriber's format (into
//! journald too); routed here, its warnings are log lines like the daemon's own.

use core::fmt::Arguments;

use iceoryx2::prelude::LogLevel;

struct ThroughTracing;

impl iceoryx2_log::Log for ThroughTracing {
    fn log(&self, level: LogLevel, origin: Arguments<'_>, message: Arguments<'_>) {
        match level {
            LogLevel::Trace => tracing::trace!("iceoryx2 {origin}: {message}"),
            LogLevel::Debug => tracing::debug!("iceoryx2 {origin}: {message}"),
            LogLevel::Info => tracing::info!("iceoryx2 {origin}: {message}"),
            LogLevel::Warn => tracing::warn!("iceoryx2 {origin}: {message}"),
            LogLevel::Error | LogLevel::Fatal => tracing::error!("iceoryx2 {origin}: {message}"),
        }
    }
}

static LOGGER: ThroughTracing = ThroughTracing;

/// Routes iceoryx2's log into tracing. Call it once, before anything opens iceoryx2: the
/// first log line fixes iceoryx2's logger for the process.
pub fn route_to_tracing() {
    // `false`: a logger was set already (only a second call): nothing to do.
    let _ = iceoryx2::prelude::set_logger(&LOGGER);
}
