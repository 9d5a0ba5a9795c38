//! `stampctl log` writes `analog.csv` (the raw snapshot's ADC codes) when the daemon's analog
//! input is enabled, and none when it is not. The snapshots are scripted and published with
//! the daemon's own ports.

use std::path::Path;

use crate::harness::{json_output, log_scripted, Sandbox};
use recording::{read_analog, Recording};
use shm_schema::{EstimateSample, RawChannel, RawSnapshot};

/// Ticks per cycle (1 kHz at 20 MHz).
const PERIOD: u64 = 20_000;
/// Cycles published.
const CYCLES: u64 = 200;
/// Cycles before the first one published: the recording's cycle 0 is daemon cycle 1000.
const FIRST: u64 = 1000;

/// The ADC codes of daemon cycle `k`.
fn adc(k: u64) -> [u16; 2] {
    [(k * 7 % 4096) as u16, (4095 - k * 3 % 4096) as u16]
}

/// Runs the logger on scripted cycles with `analog_enabled` in every estimate; returns the
/// recording directory and the logger's JSON summary.
fn log(sb: &Sandbox, analog_enabled: u8) -> (std::path::PathBuf, serde_json::Value) {
    let cycles = (FIRST..FIRST + CYCLES).map(|k| {
        let [a, b] = adc(k);
        let raw = RawSnapshot {
            sequence: k,
            cycle: k,
            freeze_ticks: PERIOD * (k + 1),
            channels: [RawChannel { enabled: 1, ..RawChannel::default() }, RawChannel::default()],
            adc_raw: [a, b, 11, 12],
            ..RawSnapshot::default()
        };
        let estimate = EstimateSample {
            sequence: k,
            cycle: k,
            freeze_ticks: raw.freeze_ticks,
            analog_enabled,
            ..EstimateSample::default()
        };
        (estimate, raw)
    });
    let (dir, out) = log_scripted(sb, cycles);
    (dir, json_output(&out))
}

#[test]
fn with_the_analog_input_enabled_the_logger_writes_the_adc_codes_of_every_cycle() {
    let sb = Sandbox::new("log-analog");
    let (dir, j) = log(&sb, 1);
    // Every cycle published, from the first, with its estimate (the logger subscribes to the
    // estimates before the raw snapshots).
    assert_eq!(j["cycles"].as_u64().unwrap(), CYCLES, "{j}");
    assert_eq!(j["unpaired"], 0, "{j}");
    let rec = Recording::read(&dir).unwrap();
    let first = rec.meta.source.extra["first_cycle"].as_integer().unwrap() as u64;
    assert_eq!(first, FIRST);
    let samples = read_analog(&dir).unwrap().expect("analog.csv is written");
    // Every cycle once, numbered and timed as in cycles.csv, with the codes of ADC inputs 1
    // and 2.
    assert_eq!(samples.len(), rec.cycles.len(), "{j}");
    for (s, c) in samples.iter().zip(&rec.cycles) {
        assert_eq!((s.cycle, s.t), (c.cycle, c.t));
        assert_eq!([s.adc_a, s.adc_b], adc(first + s.cycle));
    }
}

#[test]
fn with_the_analog_input_disabled_there_is_no_analog_file() {
    let sb = Sandbox::new("log-no-analog");
    let (dir, j) = log(&sb, 0);
    assert_eq!(j["cycles"].as_u64().unwrap(), CYCLES, "{j}");
    assert!(Recording::read(&dir).is_ok());
    assert!(!Path::new(&dir).join("analog.csv").exists());
    assert_eq!(read_analog(&dir).unwrap(), None);
}
