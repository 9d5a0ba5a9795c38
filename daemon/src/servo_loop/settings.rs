//! The loop's settings: everything it needs from the configuration, copied once.

use std::time::Duration;

use estimator::{FitConfig, TriggerMode};

use super::command_watchdog::timeout_ns;
use crate::config::{Backend, Config, StorageMode};
use crate::device::ChannelSetup;

/// Everything the loop needs from the configuration, copied once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSettings {
    /// Servo period, ns.
    pub period_ns: u64,
    /// Prediction horizon, device ticks.
    pub horizon_ticks: u64,
    /// Statistics every this many cycles.
    pub stats_every: u32,
    /// Stop after this many cycles (0: no limit).
    pub max_cycles: u64,
    /// Wait for each cycle's command (synchronous lockstep).
    pub sync: bool,
    /// Longest wait in synchronous mode.
    pub sync_timeout: Duration,
    /// The estimator's fit.
    pub fit: FitConfig,
    /// Estimated channel index (0 or 1).
    pub estimate_channel: usize,
    /// Reference channel index, if any.
    pub reference_channel: Option<usize>,
    /// Trigger mode of both channels (the estimated one as configured, the reference in
    /// normal mode).
    pub setup: [ChannelSetup; 2],
    /// Count change per cycle above which a glitch is flagged.
    pub glitch_counts: u64,
    /// Output limit, volts.
    pub limit_volts: f64,
    /// Command watchdog timeout, ns: the longer of `output.watchdog_cycles` periods and
    /// `output.watchdog_ms`.
    pub watchdog_timeout_ns: u64,
    /// Same-cycle command: wait for the answer to each estimate until the command deadline
    /// and write it in the same cycle.
    pub same_cycle: bool,
    /// Same-cycle command: the deadline, ns after the estimate's publication (at most half
    /// the period), and never later than this much before the cycle's end.
    pub command_deadline_ns: u64,
    /// First reconnect back-off, cycles.
    pub reconnect_initial_cycles: u32,
    /// Longest reconnect back-off, cycles.
    pub reconnect_max_cycles: u32,
    /// Send a [`Event::Cycle`](crate::Event::Cycle) each cycle (file output).
    pub record_cycles: bool,
}

impl LoopSettings {
    /// The loop settings of a validated configuration.
    pub fn from_config(c: &Config) -> Self {
        let ch = &c.channels;
        let delay_ticks = (f64::from(ch.skip_delay) * ch.delay_resolution_s * c.estimator.clock_hz)
            .round() as u64;
        let mode = match ch.mode {
            StorageMode::Normal => TriggerMode::Normal,
            StorageMode::Skip => TriggerMode::Skip(u32::from(ch.skip_delay)),
            StorageMode::Delay => TriggerMode::Delay(delay_ticks),
        };
        let estimate_channel = usize::from(ch.estimate - 1);
        let mut setup = [ChannelSetup::default(); 2];
        setup[estimate_channel] = ChannelSetup { mode, delay_units: ch.skip_delay };
        let period_ns = c.period_ns();
        let command_deadline_ns = (c.servo.command_deadline * period_ns as f64).round() as u64;
        // Predicting to the DAC write: one period later in the next-cycle mode, the command
        // deadline in the same-cycle mode (the latest the answer is written).
        let to_dac_ns = match (c.servo.horizon_to_dac, c.servo.same_cycle) {
            (false, _) => 0,
            (true, false) => period_ns,
            (true, true) => command_deadline_ns,
        };
        let horizon_s = c.servo.horizon_us * 1e-6 + to_dac_ns as f64 * 1e-9;
        LoopSettings {
            period_ns,
            horizon_ticks: (horizon_s * c.estimator.clock_hz).round() as u64,
            stats_every: c.servo.stats_every,
            max_cycles: c.servo.max_cycles,
            sync: c.servo.sync && c.device.backend == Backend::Virtual,
            sync_timeout: Duration::from_millis(u64::from(c.servo.sync_timeout_ms)),
            fit: FitConfig {
                adaptive: c.estimator.adaptive,
                order: c.estimator.order,
                stamps: c.estimator.stamps,
                clock_hz: c.estimator.clock_hz,
                mode,
            },
            estimate_channel,
            reference_channel: (ch.reference > 0).then(|| usize::from(ch.reference - 1)),
            setup,
            glitch_counts: u64::from(ch.glitch_counts),
            limit_volts: c.output.limit_volts,
            watchdog_timeout_ns: timeout_ns(
                c.output.watchdog_cycles,
                c.output.watchdog_ms,
                period_ns,
            ),
            same_cycle: c.servo.same_cycle,
            command_deadline_ns,
            reconnect_initial_cycles: c.device.reconnect_initial_cycles,
            reconnect_max_cycles: c.device.reconnect_max_cycles,
            record_cycles: c.record.dir.is_some(),
        }
    }
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings::from_config(&Config::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_estimates_channel_1_against_channel_2_at_1_khz() {
        let s = LoopSettings::default();
        assert_eq!(s.period_ns, 1_000_000);
        assert_eq!(s.estimate_channel, 0);
        assert_eq!(s.reference_channel, Some(1));
        assert_eq!(s.setup[0].mode, TriggerMode::Normal);
        assert_eq!(s.horizon_ticks, 0);
        assert!(!s.sync && !s.same_cycle && !s.record_cycles);
    }

    #[test]
    fn delay_mode_turns_delay_units_into_stamp_ticks() {
        let mut c = Config::default();
        c.channels.mode = StorageMode::Delay;
        c.channels.skip_delay = 4;
        c.channels.delay_resolution_s = 25e-6;
        c.estimator.clock_hz = 20e6;
        let s = LoopSettings::from_config(&c);
        // 4 units of 25 µs at 20 MHz.
        assert_eq!(s.setup[0].mode, TriggerMode::Delay(2000));
        assert_eq!(s.setup[0].delay_units, 4);
        assert_eq!(s.fit.mode, s.setup[0].mode);
        // The reference channel stores every transition.
        assert_eq!(s.setup[1].mode, TriggerMode::Normal);
    }

    #[test]
    fn the_horizon_to_the_dac_is_a_period_or_the_command_deadline() {
        let mut c = Config::default();
        c.estimator.clock_hz = 20e6;
        c.servo.horizon_to_dac = true;
        assert_eq!(LoopSettings::from_config(&c).horizon_ticks, 20_000);
        c.servo.same_cycle = true;
        c.servo.command_deadline = 0.2;
        let s = LoopSettings::from_config(&c);
        assert_eq!(s.command_deadline_ns, 200_000);
        assert_eq!(s.horizon_ticks, 4_000);
    }

    #[test]
    fn lockstep_needs_the_virtual_backend() {
        let mut c = Config::default();
        c.servo.sync = true;
        assert!(!LoopSettings::from_config(&c).sync);
        c.device.backend = Backend::Virtual;
        assert!(LoopSettings::from_config(&c).sync);
    }
}
