//! `include/stampd.h` against the Rust layout: a C program compiled with the system's `cc`
//! prints sizeof, alignment, and every field's offset and size; each must match Rust's.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command as Process;

/// One line of the layout report: `key value`, the same in Rust and in C.
type Layout = BTreeMap<String, usize>;

struct Report {
    rust: Layout,
    c_lines: String,
}

/// [`shm_schema::layouts`] as `key value` lines, and the C statements printing the same keys.
fn report() -> Report {
    let mut r = Report { rust: Layout::new(), c_lines: String::new() };
    for t in shm_schema::layouts() {
        let (name, c) = (t.name, t.c_name);
        r.rust.insert(format!("{name}.size"), t.size);
        r.rust.insert(format!("{name}.align"), t.align);
        r.c_lines += &format!(
            "  printf(\"{name}.size %zu\\n\", sizeof({c}));\n  printf(\"{name}.align %zu\\n\", (size_t)_Alignof({c}));\n"
        );
        for f in &t.fields {
            let field = f.name;
            r.rust.insert(format!("{name}.{field}.offset"), f.offset);
            r.rust.insert(format!("{name}.{field}.size"), f.size);
            r.c_lines += &format!(
                "  printf(\"{name}.{field}.offset %zu\\n\", offsetof({c}, {field}));\n  printf(\"{name}.{field}.size %zu\\n\", sizeof((({c} *)0)->{field}));\n"
            );
        }
    }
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
    assert!(out.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&out.stderr));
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
    let (_dir, file) = testkit::temp_file(
        "use.cpp",
        "#include \"stampd.h\"\nint main() { stampd_command_t c = {}; return (int)c.flags; }\n",
    );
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
    assert!(out.status.success(), "{cxx} failed:\n{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn header_constants_match_rust() {
    let checks: [(&str, u64); 18] = [
        ("STAMPD_FLAG_NO_STAMPS", shm_schema::FLAG_NO_STAMPS.into()),
        ("STAMPD_FLAG_CORRECTION_CLAMPED", shm_schema::FLAG_CORRECTION_CLAMPED.into()),
        ("STAMPD_FLAG_NO_VELOCITY", shm_schema::FLAG_NO_VELOCITY.into()),
        ("STAMPD_FLAG_DEADLINE_MISSED", shm_schema::FLAG_DEADLINE_MISSED.into()),
        ("STAMPD_FLAG_WATCHDOG_TRIPPED", shm_schema::FLAG_WATCHDOG_TRIPPED.into()),
        ("STAMPD_FLAG_NO_CONTROLLER", shm_schema::FLAG_NO_CONTROLLER.into()),
        ("STAMPD_FLAG_STOPPING", shm_schema::FLAG_STOPPING.into()),
        ("STAMPD_FLAG_TIME_STUCK", shm_schema::FLAG_TIME_STUCK.into()),
        ("STAMPD_FLAG_NOT_FINITE", shm_schema::FLAG_NOT_FINITE.into()),
        ("STAMPD_COMMAND_ENABLE", shm_schema::COMMAND_ENABLE.into()),
        ("STAMPD_COMMAND_ZERO", shm_schema::COMMAND_ZERO.into()),
        ("STAMPD_EVENT_NEW_ESTIMATE", shm_schema::EVENT_NEW_ESTIMATE as u64),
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
