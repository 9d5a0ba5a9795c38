//! Host access rules: addresses, widths, read-only and write-only registers, DAC, ADC; config
//! validation and TOML.

use hw_sim::{
    register_map as reg, ConfigError, DeviceConfig, DeviceError, Fault, FaultTrigger, MicroGiant,
    StorageMode,
};

#[allow(clippy::unwrap_used)] // test helper
fn device() -> MicroGiant {
    MicroGiant::new(DeviceConfig::default()).unwrap()
}

#[test]
fn unknown_misaligned_read_only_and_write_only_accesses_are_refused() {
    let mut dev = device();
    assert_eq!(dev.get_word(0x00), Err(DeviceError::UnknownAddress { addr: 0x00 }));
    assert_eq!(dev.put_word(0xA3, 1), Err(DeviceError::UnknownAddress { addr: 0xA3 }));
    let count = reg::stamp_count(0, 0);
    assert_eq!(
        dev.get_long(count + 1),
        Err(DeviceError::Misaligned { addr: count + 1, base: count })
    );
    assert_eq!(dev.put_word(count, 1), Err(DeviceError::ReadOnly { addr: count }));
    assert_eq!(dev.put_word(count + 1, 1), Err(DeviceError::ReadOnly { addr: count + 1 }));
    assert_eq!(
        dev.put_word(reg::ADC_IN[0], 1),
        Err(DeviceError::ReadOnly { addr: reg::ADC_IN[0] })
    );
    assert_eq!(dev.get_word(reg::FREEZE), Err(DeviceError::WriteOnly { addr: reg::FREEZE }));
    assert_eq!(dev.set_bits_word(reg::FREEZE, 1), Ok(()), "set bits on freeze freezes");
}

#[test]
fn words_read_halves_of_longs_and_longs_read_words_zero_extended() {
    let mut dev = device();
    dev.set_counts([0x1234_5678, 0]);
    dev.put_word(reg::FREEZE, 1).unwrap();
    let qd = reg::QD_COUNTER[0];
    assert_eq!(dev.get_long(qd), Ok(0x1234_5678));
    assert_eq!(dev.get_word(qd), Ok(0x5678));
    assert_eq!(dev.get_word(qd + 1), Ok(0x1234));
    dev.put_word(reg::SKIP_DELAY[1], 0xBEEF).unwrap();
    assert_eq!(dev.get_long(reg::SKIP_DELAY[1]), Ok(0xBEEF));
}

#[test]
fn status_word_keeps_writable_bits_and_ignores_writes_to_status_bits() {
    let mut dev = device();
    dev.put_word(reg::TS_STATUS[1], 0xFF04).unwrap();
    assert_eq!(dev.get_word(reg::TS_STATUS[1]), Ok(0x0004));
    dev.set_bits_word(reg::TS_STATUS[1], reg::STATUS_ENABLE).unwrap();
    assert_eq!(dev.get_word(reg::TS_STATUS[1]), Ok(0x0005));
}

#[test]
fn dac_words_map_to_plus_minus_ten_volts() {
    let mut dev = device();
    for (raw, volts) in [(0x0000u16, 0.0), (0x4000, 5.0), (0xC000, -5.0), (0x8000, -10.0)] {
        dev.put_word(reg::DAC_OUT[1], raw).unwrap();
        assert_eq!(dev.dac_volts(1), volts, "raw {raw:#x}");
        assert_eq!(dev.get_word(reg::DAC_OUT[1]), Ok(raw));
    }
    assert_eq!(dev.dac_volts(0), 0.0);
    assert_eq!(dev.dac_volts(7), 0.0, "an output the device lacks reads 0 V");
    dev.put_word(reg::DAC_OUT[0], 0x7FFF).unwrap();
    assert!((dev.dac_volts(0) - 10.0 * 32767.0 / 32768.0).abs() < 1e-12);
}

#[test]
fn adc_inputs_take_12_bit_values_and_read_live() {
    let mut dev = device();
    dev.set_adc(0, 0x0FFF).unwrap();
    dev.set_adc(1, 0x0123).unwrap();
    assert_eq!(dev.get_word(reg::ADC_IN[0]), Ok(0x0FFF));
    assert_eq!(dev.get_word(reg::ADC_IN[1]), Ok(0x0123));
    assert_eq!(
        dev.set_adc(0, 0x1000),
        Err(DeviceError::InvalidValue { addr: reg::ADC_IN[0], value: 0x1000 })
    );
    assert_eq!(dev.set_adc(2, 1), Err(DeviceError::NoSuchChannel { channel: 2 }));
    assert_eq!(dev.get_word(reg::ADC_IN[0]), Ok(0x0FFF));
}

#[test]
fn invalid_configs_are_refused_naming_the_field() {
    let base = DeviceConfig::default;
    let cases = [
        (DeviceConfig { clock_hz: 0.0, ..base() }, ConfigError::ClockHz(0.0)),
        (DeviceConfig { drift_ppm: -1e6, ..base() }, ConfigError::Drift(-1e6)),
        (DeviceConfig { start_tick: 1 << 50, ..base() }, ConfigError::StartTick(1 << 50)),
        (DeviceConfig { delay_resolution_s: -1.0, ..base() }, ConfigError::DelayResolution(-1.0)),
    ];
    for (config, expected) in cases {
        assert_eq!(MicroGiant::new(config).unwrap_err(), expected);
    }
    assert!(ConfigError::StartTick(1 << 50).to_string().contains("start_tick"));
}

#[test]
fn a_device_config_reads_from_toml_with_faults() {
    let text = r#"
        drift_ppm = 30.0
        start_tick = 1125899906842000
        [[channels]]
        mode = "skip"
        skip_delay = 3
        [[channels]]
        enabled = false
        [[faults]]
        when = { time = { start_s = 1.0, duration_s = 0.5 } }
        fault = "disconnect"
        [[faults]]
        when = { access = { first = 10, count = 1 } }
        fault = { glitch = { channel = 1, jump = -2, stamped = true } }
    "#;
    let config: DeviceConfig = toml::from_str(text).unwrap();
    assert_eq!(config.drift_ppm, 30.0);
    assert_eq!(config.clock_hz, 20e6, "unset keys keep their defaults");
    assert_eq!(config.channels[0].mode, StorageMode::Skip);
    assert_eq!(config.channels[0].skip_delay, 3);
    assert!(!config.channels[1].enabled);
    assert_eq!(config.faults.faults.len(), 2);
    assert_eq!(config.faults.faults[0].when, FaultTrigger::Time { start_s: 1.0, duration_s: 0.5 });
    assert_eq!(
        config.faults.faults[1].fault,
        Fault::Glitch { channel: 1, jump: -2, stamped: true }
    );
    MicroGiant::new(config).unwrap();

    let typo = "drift_pm = 3.0";
    let err = toml::from_str::<DeviceConfig>(typo).unwrap_err().to_string();
    assert!(err.contains("drift_pm"), "{err}");
}
