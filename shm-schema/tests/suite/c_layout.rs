//! `include/stampd.h` against the Rust layout: a C program compiled with the system's `cc`
//! prints sizeof, alignment, and every field's offset and size; each must match Rust's.

use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};
use std::path::Path;
use std::process::Command as Process;

use shm_schema::{
    Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality, Stats, Units,
};

/// Size of the field a projection points at.
fn field_size<T, F>(_: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

/// One line of the layout report: `key value`, the same in Rust and in C.
type Layout = BTreeMap<String, usize>;

struct Report {
    rust: Layout,
    c_lines: String,
}

macro_rules! layout {
    ($report:expr, $rust:ty, $c:literal, [$($field:ident),* $(,)?]) => {{
        let r: &mut Report = $report;
        let name = stringify!($rust);
        r.rust.insert(format!("{name}.size"), size_of::<$rust>());
        r.rust.insert(format!("{name}.align"), align_of::<$rust>());
        r.c_lines += &format!(
            "  printf(\"{name}.size %zu\\n\", sizeof({c}));\n  printf(\"{name}.align %zu\\n\", (size_t)_Alignof({c}));\n",
            c = $c
        );
        let mut covered = 0usize;
        $(
            let field = stringify!($field);
            let size = field_size(|s: &$rust| &s.$field);
            covered += size;
            r.rust.insert(format!("{name}.{field}.offset"), offset_of!($rust, $field));
            r.rust.insert(format!("{name}.{field}.size"), size);
            r.c_lines += &format!(
                "  printf(\"{name}.{field}.offset %zu\\n\", offsetof({c}, {field}));\n  printf(\"{name}.{field}.size %zu\\n\", sizeof((({c} *)0)->{field}));\n",
                c = $c
            );
        )*
        // Every byte is a named field: no implicit padding, and no field forgotten here.
        assert_eq!(covered, size_of::<$rust>(), "{name}: fields do not cover the struct");
    }};
}

fn report() -> Report {
    let mut r = Report {
        rust: Layout::new(),
        c_lines: String::new(),
    };
    layout!(
        &mut r,
        SampleQuality,
        "stampd_sample_quality_t",
        [residual, age_ticks, stamps_used, order, _reserved]
    );
    layout!(
        &mut r,
        EstimateSample,
        "stampd_estimate_sample_t",
        [
            sequence,
            cycle,
            freeze_ticks,
            freeze_ns,
            publish_ns,
            position,
            velocity,
            acceleration,
            count,
            reference_count,
            quality,
            flags,
            reference_valid,
            _reserved,
            wake_latency_ns,
            command_volts,
            command_cycle,
            analog_position,
            analog_rough,
            analog_flags,
            analog_enabled,
            _reserved_analog,
            command_ns,
            command_deadline_ns,
        ]
    );
    layout!(
        &mut r,
        RawStampPair,
        "stampd_raw_stamp_pair_t",
        [count, _reserved, stamp]
    );
    layout!(
        &mut r,
        RawChannel,
        "stampd_raw_channel_t",
        [
            count,
            counter_raw,
            status,
            skip_delay,
            pairs,
            trigger_mode,
            new_transitions,
            lost,
            enabled,
            _reserved,
        ]
    );
    layout!(
        &mut r,
        RawSnapshot,
        "stampd_raw_snapshot_t",
        [
            sequence,
            cycle,
            freeze_ticks,
            system_time_raw,
            freeze_ns,
            channels,
            dac_volts,
            adc_raw,
            flags,
            _reserved,
        ]
    );
    layout!(
        &mut r,
        Stats,
        "stampd_stats_t",
        [
            sequence,
            cycles,
            overruns,
            device_errors,
            reconnects,
            watchdog_trips,
            glitches,
            lost_stamp_cycles,
            wake_latency_min_ns,
            wake_latency_max_ns,
            wake_latency_mean_ns,
            compute_max_ns,
            compute_mean_ns,
            rate_hz,
            uptime_ns,
            controllers,
            estimate_subscribers,
            raw_subscribers,
            rt_obtained,
            _reserved,
            wake_latency_histogram,
            commands_late,
            commands_same_cycle,
            watchdog_cycles,
            command_deadline_ns,
            time_stuck_cycles,
            time_stuck_episodes,
            nonfinite_cycles,
            record_state,
            _reserved_record,
            record_cycles,
            record_lost_cycles,
            record_lost_transition_cycles,
            record_refused_rows,
        ]
    );
    layout!(
        &mut r,
        Command,
        "stampd_command_t",
        [sequence, cycle_answered, volts, flags, _reserved]
    );
    layout!(&mut r, Units, "stampd_units_t", [per_count, offset, name]);
    r
}

fn include_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/include"))
}

/// Compiles `source` against the header with `cc` and runs it, returning its output.
fn compile_and_run(source: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let c_file = dir.path().join("layout.c");
    let exe = dir.path().join("layout");
    std::fs::write(&c_file, source).unwrap();
    let out = Process::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .arg("-I")
        .arg(include_dir())
        .arg(&c_file)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("cc must be installed to check the C header");
    assert!(
        out.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Process::new(&exe).output().unwrap();
    assert!(run.status.success());
    String::from_utf8(run.stdout).unwrap()
}

fn parse(output: &str) -> Layout {
    output
        .lines()
        .map(|line| {
            let (key, value) = line.split_once(' ').unwrap();
            (key.to_string(), value.parse().unwrap())
        })
        .collect()
}

#[test]
fn header_layout_matches_rust_field_by_field() {
    let r = report();
    let source = format!(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"stampd.h\"\nint main(void) {{\n{}  return 0;\n}}\n",
        r.c_lines
    );
    let c = parse(&compile_and_run(&source));
    assert_eq!(c.len(), r.rust.len(), "C printed a different set of keys");
    for (key, rust) in &r.rust {
        assert_eq!(c.get(key), Some(rust), "{key}: C differs from Rust");
    }
}

#[test]
fn header_compiles_as_cpp_too() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("use.cpp");
    std::fs::write(
        &file,
        "#include \"stampd.h\"\nint main() { stampd_command_t c = {}; return (int)c.flags; }\n",
    )
    .unwrap();
    let cxx = ["c++", "g++", "clang++"]
        .into_iter()
        .find(|cxx| Process::new(cxx).arg("--version").output().is_ok());
    let Some(cxx) = cxx else {
        // CI (`.ci/run` installs g++) must run this check; elsewhere a missing compiler is
        // a reason to skip, printed, not a silent pass.
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "no C++ compiler (c++, g++, clang++) under CI=true: the C++ check of stampd.h cannot run"
        );
        eprintln!("no C++ compiler: skipping the C++ check of stampd.h (outside CI only)");
        return;
    };
    let out = Process::new(cxx)
        .args(["-std=c++11", "-Wall", "-Werror", "-fsyntax-only", "-I"])
        .arg(include_dir())
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{cxx} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn header_constants_match_rust() {
    let checks: [(&str, u64); 18] = [
        ("STAMPD_FLAG_NO_STAMPS", shm_schema::FLAG_NO_STAMPS.into()),
        (
            "STAMPD_FLAG_CORRECTION_CLAMPED",
            shm_schema::FLAG_CORRECTION_CLAMPED.into(),
        ),
        (
            "STAMPD_FLAG_NO_VELOCITY",
            shm_schema::FLAG_NO_VELOCITY.into(),
        ),
        (
            "STAMPD_FLAG_DEADLINE_MISSED",
            shm_schema::FLAG_DEADLINE_MISSED.into(),
        ),
        (
            "STAMPD_FLAG_WATCHDOG_TRIPPED",
            shm_schema::FLAG_WATCHDOG_TRIPPED.into(),
        ),
        (
            "STAMPD_FLAG_NO_CONTROLLER",
            shm_schema::FLAG_NO_CONTROLLER.into(),
        ),
        ("STAMPD_FLAG_STOPPING", shm_schema::FLAG_STOPPING.into()),
        ("STAMPD_FLAG_TIME_STUCK", shm_schema::FLAG_TIME_STUCK.into()),
        ("STAMPD_FLAG_NOT_FINITE", shm_schema::FLAG_NOT_FINITE.into()),
        ("STAMPD_COMMAND_ENABLE", shm_schema::COMMAND_ENABLE.into()),
        ("STAMPD_COMMAND_ZERO", shm_schema::COMMAND_ZERO.into()),
        (
            "STAMPD_EVENT_NEW_ESTIMATE",
            shm_schema::EVENT_NEW_ESTIMATE as u64,
        ),
        ("STAMPD_NO_CYCLE", shm_schema::NO_CYCLE),
        ("STAMPD_TRIGGER_DELAY", shm_schema::TRIGGER_DELAY.into()),
        ("STAMPD_LATENCY_BUCKETS", shm_schema::LATENCY_BUCKETS as u64),
        ("STAMPD_RECORD_OFF", shm_schema::RECORD_OFF.into()),
        ("STAMPD_RECORD_ACTIVE", shm_schema::RECORD_ACTIVE.into()),
        ("STAMPD_RECORD_STOPPED", shm_schema::RECORD_STOPPED.into()),
    ];
    let mut body = String::new();
    for (name, _) in &checks {
        body += &format!("  printf(\"{name} %llu\\n\", (unsigned long long)({name}));\n");
    }
    // Every flag of the table must exist in C, under the same name.
    for (_, name) in shm_schema::FLAG_NAMES {
        body += &format!(
            "  printf(\"STAMPD_FLAG_{name} %llu\\n\", (unsigned long long)(STAMPD_FLAG_{name}));\n"
        );
    }
    // And every analog flag (its names already carry the `ANALOG_` prefix).
    for (_, name) in shm_schema::ANALOG_FLAG_NAMES {
        body +=
            &format!("  printf(\"STAMPD_{name} %llu\\n\", (unsigned long long)(STAMPD_{name}));\n");
    }
    body += "  printf(\"STAMPD_DEFAULT_PREFIX %s\\n\", STAMPD_DEFAULT_PREFIX);\n";
    let source = format!(
        "#include <stdio.h>\n#include \"stampd.h\"\nint main(void) {{\n{body}  return 0;\n}}\n"
    );
    let output = compile_and_run(&source);
    let prefix_line = format!("STAMPD_DEFAULT_PREFIX {}", shm_schema::DEFAULT_PREFIX);
    assert!(output.lines().any(|l| l == prefix_line), "{output}");
    let c: BTreeMap<String, u64> = output
        .lines()
        .filter(|l| !l.starts_with("STAMPD_DEFAULT_PREFIX "))
        .map(|l| {
            let (k, v) = l.split_once(' ').unwrap();
            (k.to_string(), v.parse().unwrap())
        })
        .collect();
    for (name, value) in checks {
        assert_eq!(c[name], value, "{name}");
    }
    for (bit, name) in shm_schema::FLAG_NAMES {
        assert_eq!(c[&format!("STAMPD_FLAG_{name}")], u64::from(bit), "{name}");
    }
    for (bit, name) in shm_schema::ANALOG_FLAG_NAMES {
        assert_eq!(c[&format!("STAMPD_{name}")], u64::from(bit), "{name}");
    }
}
