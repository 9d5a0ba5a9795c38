//! The checks of a parsed configuration: each returns the first problem, naming its key.

use std::path::Path;

use super::{
    number, Backend, Config, CLOCK_HZ_RANGE, MAX_CPU, MAX_PREFAULT_STACK_KIB, MAX_PREFIX_BYTES,
    MAX_RATE_HZ, MIN_RATE_HZ,
};

impl Config {
    pub(super) fn check(&self) -> Result<(), (&'static str, String)> {
        self.check_loop()?;
        self.check_estimator()?;
        self.check_channels()?;
        self.check_device()?;
        self.check_output_and_rt()?;
        self.units.to_units()?;
        self.check_analog()
    }

    pub(super) fn check_loop(&self) -> Result<(), (&'static str, String)> {
        let l = &self.servo;
        if !(l.rate_hz.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&l.rate_hz)) {
            return Err((
                "loop.rate_hz",
                format!(
                    "{} Hz is out of range ({MIN_RATE_HZ} to {MAX_RATE_HZ} Hz)",
                    number(l.rate_hz)
                ),
            ));
        }
        let period_us = 1e6 / l.rate_hz;
        if f64::from(l.spin_us) >= period_us {
            return Err((
                "loop.spin_us",
                format!("{} µs is not shorter than the period of {period_us} µs", l.spin_us),
            ));
        }
        if !(l.horizon_us.is_finite() && (0.0..=1e6).contains(&l.horizon_us)) {
            return Err(("loop.horizon_us", "must be between 0 and 1e6 µs".into()));
        }
        if l.stats_every == 0 {
            return Err(("loop.stats_every", "must be at least 1 cycle".into()));
        }
        if l.sync && self.device.backend != Backend::Virtual {
            return Err((
                "loop.sync",
                "the synchronous mode needs device.backend = \"virtual\"".into(),
            ));
        }
        if l.sync_timeout_ms == 0 {
            return Err(("loop.sync_timeout_ms", "must be at least 1 ms".into()));
        }
        if !(l.command_deadline.is_finite() && (0.01..=0.5).contains(&l.command_deadline)) {
            return Err((
                "loop.command_deadline",
                format!(
                    "{} is not a fraction of the period between 0.01 and 0.5",
                    l.command_deadline
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn check_estimator(&self) -> Result<(), (&'static str, String)> {
        let e = &self.estimator;
        if e.order > estimator::MAX_ORDER {
            return Err((
                "estimator.order",
                format!("{} is above the highest order {}", e.order, estimator::MAX_ORDER),
            ));
        }
        if e.stamps < e.order + 1 {
            return Err((
                "estimator.stamps",
                format!(
                    "order {} needs at least {} stamps (order + 1), got {}",
                    e.order,
                    e.order + 1,
                    e.stamps
                ),
            ));
        }
        if usize::from(e.stamps) > estimator::MAX_STAMPS {
            return Err((
                "estimator.stamps",
                format!(
                    "{} is more than the {} stamps the estimator keeps",
                    e.stamps,
                    estimator::MAX_STAMPS
                ),
            ));
        }
        if !(e.clock_hz.is_finite() && CLOCK_HZ_RANGE.contains(&e.clock_hz)) {
            return Err((
                "estimator.clock_hz",
                format!(
                    "{} Hz is not a plausible stamp clock ({:e} to {:e} Hz)",
                    number(e.clock_hz),
                    CLOCK_HZ_RANGE.start(),
                    CLOCK_HZ_RANGE.end()
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn check_channels(&self) -> Result<(), (&'static str, String)> {
        let c = &self.channels;
        if !(1..=2).contains(&c.estimate) {
            return Err(("channels.estimate", format!("{} is not 1 or 2", c.estimate)));
        }
        if c.reference > 2 {
            return Err(("channels.reference", format!("{} is not 0 (none), 1 or 2", c.reference)));
        }
        if c.reference == c.estimate {
            return Err(("channels.reference", "must differ from channels.estimate".into()));
        }
        if !(c.delay_resolution_s.is_finite() && c.delay_resolution_s > 0.0) {
            return Err(("channels.delay_resolution_s", "must be positive".into()));
        }
        if c.ch1_counts_per_rev == 0 || c.ch2_counts_per_rev == 0 {
            return Err((
                "channels.ch1_counts_per_rev",
                "counts per revolution must be at least 1".into(),
            ));
        }
        if c.glitch_counts == 0 {
            return Err(("channels.glitch_counts", "must be at least 1".into()));
        }
        Ok(())
    }

    pub(super) fn check_device(&self) -> Result<(), (&'static str, String)> {
        let d = &self.device;
        if d.backend == Backend::Vendor && d.vendor.library.is_none() {
            return Err((
                "device.vendor.library",
                "required with device.backend = \"vendor\"".into(),
            ));
        }
        if d.backend == Backend::Vendor && (d.scenario.is_some() || d.sim_device.is_some()) {
            return Err((
                "device.scenario",
                "only the simulated backends (sim, virtual) take a scenario".into(),
            ));
        }
        if d.reconnect_initial_cycles == 0 {
            return Err(("device.reconnect_initial_cycles", "must be at least 1".into()));
        }
        if d.reconnect_max_cycles < d.reconnect_initial_cycles {
            return Err((
                "device.reconnect_max_cycles",
                "must not be below device.reconnect_initial_cycles".into(),
            ));
        }
        Ok(())
    }

    pub(super) fn check_output_and_rt(&self) -> Result<(), (&'static str, String)> {
        let o = &self.output;
        if !(o.limit_volts.is_finite() && o.limit_volts > 0.0 && o.limit_volts <= 10.0) {
            return Err((
                "output.limit_volts",
                format!("{} V is not in (0, 10] V", number(o.limit_volts)),
            ));
        }
        if o.watchdog_cycles == 0 {
            return Err(("output.watchdog_cycles", "must be at least 1 cycle".into()));
        }
        if !(o.watchdog_ms.is_finite() && (0.0..=10_000.0).contains(&o.watchdog_ms)) {
            return Err((
                "output.watchdog_ms",
                format!("{} ms is not between 0 and 10000 ms", o.watchdog_ms),
            ));
        }
        let r = &self.realtime;
        if !(1..=99).contains(&r.priority) {
            return Err((
                "realtime.priority",
                format!("{} is not a SCHED_FIFO priority (1 to 99)", r.priority),
            ));
        }
        if !(-1..=MAX_CPU).contains(&r.cpu) {
            return Err((
                "realtime.cpu",
                format!("{} is not a CPU number (0 to {MAX_CPU}) or -1", r.cpu),
            ));
        }
        if !(-1..=MAX_CPU).contains(&r.relay_cpu) {
            return Err((
                "realtime.relay_cpu",
                format!("{} is not a CPU number (0 to {MAX_CPU}) or -1", r.relay_cpu),
            ));
        }
        if r.prefault_stack_kib > MAX_PREFAULT_STACK_KIB {
            return Err((
                "realtime.prefault_stack_kib",
                format!("{} KiB is more than {MAX_PREFAULT_STACK_KIB} KiB", r.prefault_stack_kib),
            ));
        }
        self.check_ipc()
    }

    pub(super) fn check_ipc(&self) -> Result<(), (&'static str, String)> {
        if self.ipc.prefix.is_empty() || self.ipc.prefix.ends_with('/') {
            return Err(("ipc.prefix", "must be non-empty and not end with '/'".into()));
        }
        let prefix_len = self.ipc.prefix.len();
        if prefix_len > MAX_PREFIX_BYTES {
            return Err((
                "ipc.prefix",
                format!(
                    "{prefix_len} bytes, more than {MAX_PREFIX_BYTES} (iceoryx2 service names, \
                     `<prefix>/estimate-event` the longest, are at most 255 bytes)"
                ),
            ));
        }
        // iceoryx2 adds `/` when it is missing.
        let root_len = self.ipc.root.trim_end_matches('/').len() + 1;
        if !self.ipc.root.is_empty() && root_len > ipc::MAX_ROOT_BYTES {
            return Err((
                "ipc.root",
                format!(
                    "{root_len} bytes with the final '/', more than {} (iceoryx2 builds paths of \
                     at most 255 bytes on it)",
                    ipc::MAX_ROOT_BYTES
                ),
            ));
        }
        if !self.ipc.root.is_empty() && !Path::new(&self.ipc.root).is_absolute() {
            return Err((
                "ipc.root",
                format!(
                    "{:?} is relative: give an absolute path (or none for iceoryx2's default)",
                    crate::excerpt::cut(&self.ipc.root, 80)
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ConfigError;

    fn invalid_key(c: &Config) -> &'static str {
        match c.validate("<test>") {
            Err(ConfigError::Invalid { key, .. }) => key,
            other => panic!("expected an invalid key, got {other:?}"),
        }
    }

    #[test]
    fn the_defaults_are_valid() {
        assert!(Config::default().validate("<test>").is_ok());
    }

    #[test]
    fn a_rate_outside_the_range_names_its_key() {
        for rate in [MIN_RATE_HZ - 1.0, MAX_RATE_HZ + 1.0, f64::NAN] {
            let mut c = Config::default();
            c.servo.rate_hz = rate;
            assert_eq!(invalid_key(&c), "loop.rate_hz", "{rate}");
        }
    }

    #[test]
    fn an_implausible_stamp_clock_names_its_key() {
        let mut c = Config::default();
        c.estimator.clock_hz = *CLOCK_HZ_RANGE.end() * 10.0;
        assert_eq!(invalid_key(&c), "estimator.clock_hz");
    }

    #[test]
    fn the_vendor_backend_needs_a_library() {
        let mut c = Config::default();
        c.device.backend = Backend::Vendor;
        assert_eq!(invalid_key(&c), "device.vendor.library");
    }

    #[test]
    fn an_output_limit_beyond_10_v_names_its_key() {
        let mut c = Config::default();
        c.output.limit_volts = 10.5;
        assert_eq!(invalid_key(&c), "output.limit_volts");
    }

    #[test]
    fn a_prefix_ending_in_a_slash_names_its_key() {
        let mut c = Config::default();
        c.ipc.prefix = "stampd/".into();
        assert_eq!(invalid_key(&c), "ipc.prefix");
    }
}
