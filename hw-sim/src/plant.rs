//! The seam between the physical world and the device: a [`Plant`] advances true time and
//! emits every encoder transition, exactly timed, in time order.

/// One encoder transition at its exact true time, as the world produces it.
///
/// The device latches `time_s` on its own (drifting) 50 ns stamp clock and wraps `count`
/// to its 32-bit counter; the world knows nothing of either.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// Encoder channel index: 0 for channel 1 (motor end), 1 for channel 2 (load end).
    pub channel: u8,
    /// True time of the transition, seconds since the start of the simulation.
    pub time_s: f64,
    /// Quadrature count after the transition, unwrapped.
    pub count: i64,
}

/// Everything on the device's inputs and outputs: amplifier, motor, shaft, encoders.
///
/// Implementations are deterministic: the same construction and the same sequence of calls
/// give bit-identical edges.
pub trait Plant {
    /// Advances true time from its current value to `t_end_s`, with the DAC output
    /// `dac_volts` held constant over the interval, and passes every encoder transition of
    /// the interval to `sink` in non-decreasing time order.
    fn advance(&mut self, t_end_s: f64, dac_volts: f64, sink: &mut dyn FnMut(Edge));

    /// The current true time, seconds.
    fn time_s(&self) -> f64;

    /// Truth: the current angle of each channel's encoder disk, in that channel's counts
    /// (the value an ideal, infinitely fine encoder would show; effects excluded).
    fn truth_counts(&self) -> [f64; 2];

    /// The current count of each channel (what the device's counters hold, unwrapped).
    fn counts(&self) -> [i64; 2];

    /// Both ADC inputs sampled at once at the current time, raw 12-bit codes; `None` (the
    /// default) when the plant drives no ADC input. The simulator calls it at every freeze.
    fn sample_adc(&mut self) -> Option<[u16; 2]> {
        None
    }
}

/// A boxed plant is a plant, so the concrete plant can be chosen at run time
/// (`Simulator<Box<dyn Plant + Send>>`).
impl<P: Plant + ?Sized> Plant for Box<P> {
    fn advance(&mut self, t_end_s: f64, dac_volts: f64, sink: &mut dyn FnMut(Edge)) {
        (**self).advance(t_end_s, dac_volts, sink);
    }
    fn time_s(&self) -> f64 {
        (**self).time_s()
    }
    fn truth_counts(&self) -> [f64; 2] {
        (**self).truth_counts()
    }
    fn counts(&self) -> [i64; 2] {
        (**self).counts()
    }
    fn sample_adc(&mut self) -> Option<[u16; 2]> {
        (**self).sample_adc()
    }
}
