//! The C library as a user installs it: `packaging/`'s pkg-config file and CMake package,
//! staged with the built libraries and `stampd.h` in a prefix laid out like the Debian
//! package's (`lib/`, `include/`, `lib/pkgconfig/`, `lib/cmake/stampd_client/`). The C
//! example is built through pkg-config; the C++ example through CMake, and it holds a speed
//! on the simulated motor through the real daemon. CI installs cmake and g++ (`.ci/run`).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use crate::harness::{library_dir, run, Daemon, Sandbox};

fn manifest() -> PathBuf {
    crate::harness::client_lib_dir()
}

/// `<sandbox>/prefix` holding the libraries, the header and the packaging files.
fn stage_prefix(sb: &Sandbox) -> PathBuf {
    let prefix = sb.path("prefix");
    let lib = prefix.join("lib");
    for dir in ["include", "lib/pkgconfig", "lib/cmake/stampd_client"] {
        std::fs::create_dir_all(prefix.join(dir)).unwrap();
    }
    for file in ["libstampd_client.a", "libstampd_client.so"] {
        let built = library_dir(file).join(file);
        assert!(
            built.exists(),
            "{} is missing: `cargo build -p client-lib` builds it",
            built.display()
        );
        std::fs::copy(&built, lib.join(file)).unwrap();
    }
    let copy = |from: &str, to: &Path| {
        std::fs::copy(manifest().join(from), to).unwrap();
    };
    copy("../shm-schema/include/stampd.h", &prefix.join("include/stampd.h"));
    copy("packaging/stampd_client.pc", &lib.join("pkgconfig/stampd_client.pc"));
    for file in ["stampd_clientConfig.cmake", "stampd_clientConfigVersion.cmake"] {
        copy(&format!("packaging/cmake/{file}"), &lib.join("cmake/stampd_client").join(file));
    }
    prefix
}

fn check_built(out: &std::process::Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A tool the test needs, with the hint that CI installs it.
fn tool(name: &str) -> Command {
    let found = Command::new(name).arg("--version").output();
    assert!(
        found.is_ok_and(|o| o.status.success()),
        "`{name}` is not installed (`.ci/run` installs it with apt)"
    );
    Command::new(name)
}

/// `pkg-config --define-prefix ARGS stampd_client` against the staged prefix.
fn pkg_config(prefix: &Path, args: &[&str]) -> Vec<String> {
    let mut cmd = tool("pkg-config");
    cmd.env("PKG_CONFIG_PATH", prefix.join("lib/pkgconfig"))
        .arg("--define-prefix")
        .args(args)
        .arg("stampd_client");
    let out = run(cmd, Duration::from_secs(30));
    check_built(&out, "pkg-config");
    String::from_utf8(out.stdout).unwrap().split_whitespace().map(str::to_string).collect()
}

#[test]
fn packaging_files_carry_the_crate_version() {
    let version = env!("CARGO_PKG_VERSION");
    let pc = std::fs::read_to_string(manifest().join("packaging/stampd_client.pc")).unwrap();
    assert!(
        pc.lines().any(|l| l == format!("Version: {version}")),
        "stampd_client.pc: Version is not {version}"
    );
    let cmake = std::fs::read_to_string(
        manifest().join("packaging/cmake/stampd_clientConfigVersion.cmake"),
    )
    .unwrap();
    assert!(
        cmake.contains(&format!("set(PACKAGE_VERSION \"{version}\")")),
        "stampd_clientConfigVersion.cmake: PACKAGE_VERSION is not {version}"
    );
}

#[test]
fn the_c_example_builds_through_pkg_config_shared_and_static() {
    let sb = Sandbox::new("pc");
    let prefix = stage_prefix(&sb);
    let libdir = prefix.join("lib");
    assert_eq!(pkg_config(&prefix, &["--variable=libdir"]), [libdir.display().to_string()]);
    let source = manifest().join("examples/c/pid.c");

    let shared = sb.path("pid_shared");
    let mut cc = tool("cc");
    cc.args(["-std=c11", "-Wall", "-Wextra", "-Werror"])
        .arg(&source)
        .args(pkg_config(&prefix, &["--cflags", "--libs"]))
        .arg(format!("-Wl,-rpath,{}", libdir.display()))
        .args(["-lm", "-o"])
        .arg(&shared);
    check_built(&run(cc, Duration::from_secs(120)), "cc (shared)");

    // Static: the archive named, and the libraries it needs from `--static --libs-only-l`
    // (less -lstampd_client itself, which would find nothing without -L).
    let needs: Vec<String> = pkg_config(&prefix, &["--static", "--libs-only-l"])
        .into_iter()
        .filter(|l| l != "-lstampd_client")
        .collect();
    assert!(needs.contains(&"-lpthread".to_string()), "{needs:?}");
    let fixed = sb.path("pid_static");
    let mut cc = tool("cc");
    cc.args(["-std=c11", "-Wall", "-Wextra", "-Werror"])
        .args(pkg_config(&prefix, &["--cflags"]))
        .arg(&source)
        .arg(libdir.join("libstampd_client.a"))
        .args(&needs)
        .args(["-lm", "-o"])
        .arg(&fixed);
    check_built(&run(cc, Duration::from_secs(120)), "cc (static)");

    // Both run and reach the library: no daemon under this prefix.
    for exe in [&shared, &fixed] {
        let mut pid = Command::new(exe);
        pid.arg(&sb.prefix).arg(sb.root()).args(["10", "1"]);
        let out = run(pid, Duration::from_secs(60));
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("stampd_open: no stampd serves this prefix"), "{err}");
    }
}

#[test]
fn the_cpp_example_builds_with_cmake_and_holds_a_speed() {
    let sb = Sandbox::new("cpp");
    let prefix = stage_prefix(&sb);
    let build = sb.path("build");
    let mut configure = tool("cmake");
    configure
        .arg("-S")
        .arg(manifest().join("examples/cpp"))
        .arg("-B")
        .arg(&build)
        .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display()))
        .arg(format!("-DCMAKE_BUILD_RPATH={}", prefix.join("lib").display()));
    check_built(&run(configure, Duration::from_secs(120)), "cmake configure");
    let mut make = tool("cmake");
    make.arg("--build").arg(&build);
    check_built(&run(make, Duration::from_secs(300)), "cmake --build");

    let config = sb.lockstep_motor_config(500, "stats_every = 100\n");
    let _d = Daemon::start(&sb, &config);
    let mut controller = Command::new(build.join("speed_controller"));
    controller.arg(&sb.prefix).arg(sb.root()).args(["2000", "2000"]);
    let out = run(controller, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&out.stdout);
    check_built(&out, "speed_controller");
    println!("{stdout}");
    let field = |name: &str| -> f64 {
        let rest = stdout.split(&format!("{name}=")).nth(1).unwrap();
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    // The last second at 2000 counts/s: on average within 0.5 % of the set speed, and the
    // RMS error (cogging, friction, estimate noise) within 2 %.
    assert!(field("mean_speed_error").abs() < 10.0, "{stdout}");
    assert!(field("rms_speed_error") < 40.0, "{stdout}");
    assert!(stdout.contains("daemon: 1000.0 Hz"), "{stdout}");
}
