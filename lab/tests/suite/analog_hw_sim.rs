//! The calibration on hw-sim's recording of the seed's set-up (`hw-sim/scenarios/analog-seed.toml`),
//! against the simulator's truth (`REC.truth-analog.csv`), and through the command line.

use std::path::{Path, PathBuf};

use crate::analog_common::{exact_table_of, table_error_bound};
use std::process::Command;

use lab::analog::{
    add_plant, calibrate, diagnose_plant, verify, AnalogInput, Plant, PlantEffect, TableConfig,
};

fn seed_recording(dir: &Path) -> PathBuf {
    seed_recording_with(dir, "", &[])
}

/// The simulator's seeds and the two triangle currents (as shipped: 0.33 V at 0.5 Hz; and
/// 0.4 V at 0.6 Hz) the seed's tests run on: `--set` overrides of the scenario.
const SEEDS: [u64; 3] = [1, 2, 3];
const MOTIONS: [&[&str]; 2] = [&[], &["command.amplitude=0.4", "command.frequency=0.6"]];

/// Every seed and motion's overrides.
fn variations() -> Vec<Vec<String>> {
    SEEDS
        .iter()
        .flat_map(|seed| {
            MOTIONS.iter().map(move |m| {
                let mut sets = vec![format!("seed={seed}")];
                sets.extend(m.iter().map(|s| s.to_string()));
                sets
            })
        })
        .collect()
}

/// The seed's scenario with `motor` appended to `[plant.motor]` and `sets` applied.
fn seed_recording_with(dir: &Path, motor: &str, sets: &[String]) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios/analog-seed.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace("viscous = 0.0001\n", &format!("viscous = 0.0001\n{motor}\n"));
    let scenario = hw_sim::Scenario::parse(&text, "analog-seed", sets).unwrap();
    let out = dir.join(format!("seed{}", sets.join(",")));
    hw_sim::record(&scenario, &out, &mut |_, _| {}).unwrap();
    out
}

/// The seed scenario's noise-free signals (`hw-sim/scenarios/analog-seed.toml`, as
/// hw-sim's analog encoder model defines them: offsets as fractions of the amplitude,
/// b's amplitude 1 + mismatch, b leading by 90° + the phase error, a 3rd harmonic of 4 %).
fn seed_signals(tau: f64) -> (f64, f64) {
    let th = std::f64::consts::TAU * tau;
    let thb = th + 5f64.to_radians();
    let a = th.sin() + 0.04 * (3.0 * th).sin();
    let b = thb.cos() + 0.04 * (3.0 * thb).cos();
    (2048.0 + 1800.0 * (a + 0.03), 2048.0 + 1800.0 * 1.04 * (b - 0.02))
}

/// [`table_error_bound`] for the seed's scenario, conservatively: the larger variance (3.04,
/// track b) over the smaller amplitude (track a's 1800 codes, less its 4 % 3rd harmonic).
fn seed_table_error_bound() -> f64 {
    let exact = exact_table_of(TableConfig::default().points, seed_signals);
    table_error_bound(&exact, TableConfig::default().kernel, 3.04, 1800.0 * 0.96)
}

/// On 3 seeds × 2 currents: the table within the bound the scenario's noise variances give
/// (not the lab's own estimate), against hw-sim's truth and against the exact table computed
/// here from the scenario's signals; the corrected position 5× better than the rough one.
#[test]
fn hw_sim_seed_setup_calibrates_within_the_seed_accuracy() {
    let dir = tempfile::tempdir().unwrap();
    let bound = seed_table_error_bound();
    let plant = Plant::default();
    let cfg = TableConfig::default();
    let exact = exact_table_of(cfg.points, seed_signals);
    for sets in variations() {
        let rec = seed_recording_with(dir.path(), "", &sets);
        let input = AnalogInput::read(&rec, plant.current_per_volt).unwrap();
        let cal = calibrate(&input, &plant, &cfg).unwrap();
        let v = verify(&input, &plant, &cfg, &cal, false).unwrap();
        let t = v.truth.as_ref().expect("hw-sim writes the truth beside the recording");
        eprintln!(
            "{sets:?}: table error {:.3e} (bound {bound:.3e}), corrected {:.3e} rough {:.3e}",
            t.table_error, t.corrected_error.rms, t.rough_error.rms
        );
        assert!(
            t.table_error <= bound,
            "{sets:?}: table error {} above the noise bound {bound}",
            t.table_error
        );
        // The truth's table is built with the lab's own table code; also compare with the
        // table computed here from the scenario's signals alone.
        let independent = cal.table.max_difference(&exact);
        assert!(
            independent <= bound,
            "{sets:?}: table error against the scenario's exact table {independent} above the noise bound {bound}"
        );
        assert!(
            t.corrected_error.rms <= t.rough_error.rms / 5.0,
            "{sets:?}: {:?} vs {:?}",
            t.corrected_error,
            t.rough_error
        );
    }
}

/// Runs `stamp-lab` with `args`: success, stdout, stderr.
fn stamp_lab(args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_stamp-lab")).args(args).output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.success(), text(&out.stdout), text(&out.stderr))
}

/// Runs `stamp-lab` with `args`, which must succeed; its stdout.
fn ok(args: &[&std::ffi::OsStr]) -> String {
    let (success, stdout, stderr) = stamp_lab(args);
    assert!(success, "{stderr}");
    stdout
}

#[test]
fn command_line_writes_table_plant_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let rec = seed_recording(dir.path());
    let (table, report, plant) =
        (dir.path().join("table.toml"), dir.path().join("report"), dir.path().join("p.toml"));
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    let text = ok(&[
        os("calibrate-analog"),
        rec.as_os_str(),
        os("-o"),
        table.as_os_str(),
        os("--report"),
        report.as_os_str(),
    ]);
    assert!(text.contains("against the truth"), "{text}");
    let t = lab::analog::Table::load(&table).unwrap();
    assert_eq!((t.lines, t.points.len()), (1000, 600));
    let toml = std::fs::read_to_string(&table).unwrap();
    assert!(toml.starts_with("[analog_calibration]"), "{toml}");
    for f in [
        "index.md",
        "residual.png",
        "velocity.png",
        "table.png",
        "disturbance.png",
        "sensitivity_j.png",
        "sensitivity_b_f.png",
        "sensitivity_k_t.png",
    ] {
        if f.ends_with(".png") {
            let facts = plot_style::PngFacts::read(&report.join(f)).unwrap();
            assert!(facts.is_plot(900, 520), "{f}: {facts:?}");
        } else {
            assert!(report.join(f).exists(), "{f}");
        }
    }
    let md = std::fs::read_to_string(report.join("index.md")).unwrap();
    assert!(
        md.contains("## Sensitivity") && md.contains("| 2 |") && md.contains("## Plant diagnosis"),
        "{md}"
    );

    assert!(ok(&[os("diagnose-plant"), rec.as_os_str()]).contains("explained"));
    ok(&[
        os("add-plant"),
        rec.as_os_str(),
        os("--effect"),
        os("coulomb"),
        os("-o"),
        plant.as_os_str(),
    ]);
    Plant::load(&plant).unwrap();
    let json = ok(&[
        os("calibrate-analog"),
        rec.as_os_str(),
        os("--plant"),
        plant.as_os_str(),
        os("-o"),
        table.as_os_str(),
        os("--json"),
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["truth"]["table_error"].as_f64().unwrap() <= seed_table_error_bound(), "{json}");

    let (success, _, stderr) =
        stamp_lab(&[os("diagnose-plant"), rec.as_os_str(), os("--center"), os("2048")]);
    assert!(!success && stderr.contains("--center"), "{stderr}");
    assert!(ok(&[
        os("diagnose-plant"),
        rec.as_os_str(),
        os("--center"),
        os("2048,2047"),
        os("--amplitude"),
        os("1800,1790")
    ])
    .contains("explained"));

    let nowhere = dir.path().join("nowhere");
    let (success, _, stderr) =
        stamp_lab(&[os("calibrate-analog"), nowhere.as_os_str(), os("-o"), table.as_os_str()]);
    assert!(!success && stderr.contains("nowhere"), "{stderr}");
    let (success, _, stderr) = stamp_lab(&[
        os("add-plant"),
        rec.as_os_str(),
        os("--effect"),
        os("stiction"),
        os("-o"),
        plant.as_os_str(),
    ]);
    assert!(!success && stderr.contains("unknown plant effect `stiction`"), "{stderr}");
}

/// The real-time side (`estimator::AnalogInterpolator`) with the table this calibration wrote:
/// its position against the truth is as good as the lab's corrected one.
#[test]
fn the_estimator_applies_the_table_as_the_lab_does() {
    let dir = tempfile::tempdir().unwrap();
    let rec = seed_recording(dir.path());
    let plant = Plant::default();
    // Settings other than the defaults on both sides: the normalisation must be the same.
    let (center, amplitude) = ([2050.0, 2040.0], [1750.0, 1850.0]);
    let signals = lab::analog::Signals { center, amplitude };
    let input = AnalogInput::read_with(&rec, plant.current_per_volt, signals).unwrap();
    let cal = calibrate(&input, &plant, &TableConfig::default()).unwrap();
    let table = estimator::CalibrationTable::new(&cal.table.points).unwrap();
    let cfg = estimator::AnalogConfig { center, amplitude, ..estimator::AnalogConfig::default() };
    let mut rt = estimator::AnalogInterpolator::new(cfg, table).unwrap();
    let truth = input.truth.as_ref().unwrap();
    let (mut rough, mut corrected) = (Vec::new(), Vec::new());
    for (k, t) in truth.iter().enumerate() {
        let adc = [input.a[k] as u16, input.b[k] as u16];
        let e = rt.update(adc, input.count[k]);
        // The estimator's own checks (a slow reversal may look like a stuck channel) are
        // its business; a flagged sample carries no analog position to compare.
        if e.flags.contains(estimator::AnalogFlags::INVALID) {
            continue;
        }
        assert!(
            (e.tau_a - cal.tau_a[k]).abs() < 1e-12 || (e.tau_a - cal.tau_a[k]).abs() > 1.0 - 1e-12
        );
        rough.push(e.rough - t);
        corrected.push(e.position - t);
    }
    let (r, c) = (lab::analog::Spread::of(&rough), lab::analog::Spread::of(&corrected));
    eprintln!("estimator: rough {r:?} corrected {c:?}");
    assert!(rough.len() * 10 >= truth.len() * 9, "{} of {} valid", rough.len(), truth.len());
    assert!(c.rms <= r.rms / 5.0, "{c:?} vs {r:?}");
}

/// A Coulomb friction hw-sim has and the default plant does not is found without channel 2,
/// on 3 seeds × 2 currents.
#[test]
fn hidden_coulomb_friction_in_hw_sim_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let plant = Plant::default();
    let cfg = TableConfig::default();
    for sets in variations() {
        let rec = seed_recording_with(dir.path(), "coulomb = 0.0001", &sets);
        let input = AnalogInput::read(&rec, plant.current_per_volt).unwrap();
        let d = diagnose_plant(&input, &plant, &cfg).unwrap();
        assert_eq!(
            d.best().map(|b| b.effect),
            Some(PlantEffect::Coulomb),
            "{sets:?}: {}",
            d.text()
        );
        let fitted = add_plant(&input, &plant, PlantEffect::Coulomb, &cfg).unwrap();
        assert!((fitted.coulomb - 0.0001).abs() < 0.2 * 0.0001, "{sets:?}: {}", fitted.coulomb);
        let smoothed_error = |p: &Plant| {
            let cal = calibrate(&input, p, &cfg).unwrap();
            verify(&input, p, &cfg, &cal, false).unwrap().truth.unwrap().smoothed_error.rms
        };
        let (before, after) = (smoothed_error(&plant), smoothed_error(&fitted));
        eprintln!(
            "{sets:?}: coulomb {:.4e}, smoothed position error rms {before:.6} -> {after:.6}",
            fitted.coulomb
        );
        assert!(after < before, "{sets:?}: {before} -> {after}");
    }
}

/// lab/ANALOG.md, as a user reads it.
fn analog_md() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("ANALOG.md");
    std::fs::read_to_string(path).unwrap()
}

/// The lines of the first fenced block of `kind` (```sh, ```text) in `doc`.
fn block<'a>(doc: &'a str, kind: &str) -> Vec<&'a str> {
    let start = doc.find(&format!("```{kind}\n")).unwrap() + kind.len() + 4;
    let len = doc[start..].find("```").unwrap();
    doc[start..start + len].lines().collect()
}

/// The numbers in `line`, each with the size of its last printed digit.
fn figures(line: &str) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(k) = rest.find(|c: char| c.is_ascii_digit()) {
        let tail = &rest[k..];
        let len = tail
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
            .unwrap_or(tail.len());
        let text = tail[..len].trim_end_matches(['.', '-', 'e']);
        let negative = rest[..k].ends_with('-') || rest[..k].ends_with('−');
        if let Ok(v) = text.parse::<f64>() {
            let (mantissa, exp) = text.split_once('e').unwrap_or((text, "0"));
            let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
            let unit = 10f64.powi(exp.parse::<i32>().unwrap_or(0) - decimals);
            out.push((if negative { -v } else { v }, unit));
        }
        rest = &tail[text.len().max(1)..];
    }
    out
}

/// `line` with its numbers blanked: the shape a run's line must have to be the same line.
fn shape(line: &str) -> String {
    let mut s = String::new();
    let mut in_number = false;
    for c in line.chars() {
        let digit = c.is_ascii_digit() || (in_number && (c == '.' || c == 'e'));
        if digit && !in_number {
            s.push('#');
        } else if !digit {
            s.push(c);
        }
        in_number = digit;
    }
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Whether `run` agrees with the document's `quoted` to its last printed digit (one unit,
/// for rounding) or 2 %.
fn agrees(quoted: (f64, f64), run: f64) -> bool {
    (quoted.0 - run).abs() <= (1.01 * quoted.1).max(0.02 * quoted.0.abs())
}

/// The pair "A → B" that follows `after` in `prose` at or beyond `*from` (which moves past
/// it), each figure with its last digit's size.
fn quoted_pair(prose: &str, from: &mut usize, after: &str) -> [(f64, f64); 2] {
    let k = prose[*from..].find(after).unwrap_or_else(|| panic!("ANALOG.md lost `{after}`"))
        + *from
        + after.len();
    *from = k;
    let end = prose[k..].char_indices().nth(60).map_or(prose.len(), |(e, _)| k + e);
    let f = figures(&prose[k..end]);
    assert!(f.len() >= 2, "no `A → B` after `{after}`");
    [f[0], f[1]]
}

/// lab/ANALOG.md's walkthrough, run as written (its `/tmp/aseed` in a temporary directory):
/// every line of output it quotes must come out with the same figures, and the `--json`
/// figures its prose quotes must too. The document cannot go stale unnoticed.
#[test]
fn the_analog_walkthrough_prints_what_analog_md_quotes() {
    let doc = analog_md();
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("aseed");
    let rec_arg = rec.display().to_string();
    let mut output = String::new();
    for line in block(&doc, "sh") {
        let command = line.split('#').next().unwrap().replace("/tmp/aseed", &rec_arg);
        let words: Vec<&str> = command.split_whitespace().collect();
        match words.first() {
            Some(&"hw-sim") => {
                let arg = |name: &str| {
                    words
                        .windows(2)
                        .filter(|w| w[0] == name)
                        .map(|w| w[1].to_string())
                        .collect::<Vec<_>>()
                };
                let scenario =
                    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(&arg("--scenario")[0]);
                let text = std::fs::read_to_string(&scenario).unwrap();
                let s = hw_sim::Scenario::parse(&text, "analog-seed", &arg("--set")).unwrap();
                hw_sim::record(&s, Path::new(&arg("--out")[0]), &mut |_, _| {}).unwrap();
            }
            Some(&"stamp-lab") => {
                let out = Command::new(env!("CARGO_BIN_EXE_stamp-lab"))
                    .args(&words[1..])
                    .current_dir(dir.path())
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "{command}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                output += &String::from_utf8_lossy(&out.stdout);
            }
            other => panic!("ANALOG.md runs {other:?}: teach this test"),
        }
    }
    let lines: Vec<&str> = output.lines().collect();
    let mut next = 0;
    for quoted in block(&doc, "text") {
        // The recorder's own line, and the elided rows of a ranking.
        if quoted.starts_with("/tmp/aseed:") || quoted.trim() == "…" {
            continue;
        }
        let at =
            lines[next..].iter().position(|l| shape(l) == shape(quoted)).unwrap_or_else(|| {
                panic!("ANALOG.md quotes\n{quoted}\nwhich the run no longer prints:\n{output}")
            });
        let run = lines[next + at];
        for (q, r) in figures(quoted).into_iter().zip(figures(run)) {
            assert!(agrees(q, r.0), "ANALOG.md quotes\n{quoted}\nthe run prints\n{run}");
        }
        next += at + 1;
    }

    // The prose's figures, from `calibrate-analog --json` without and with the fitted plant.
    let json = |plant: &[&str]| -> serde_json::Value {
        let out = Command::new(env!("CARGO_BIN_EXE_stamp-lab"))
            .args(["calibrate-analog", &rec_arg, "-o", "t.toml", "--json"])
            .args(plant)
            .current_dir(dir.path())
            .output()
            .unwrap();
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (before, after) = (json(&[]), json(&["--plant", "plant.toml"]));
    let prose = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut from = 0;
    for (after_text, key) in [
        ("(0.0002 → 0.0001 line; `--json`: ", "/truth/table_error"),
        ("`truth.smoothed_error` rms ", "/truth/smoothed_error/rms"),
        ("line, max ", "/truth/smoothed_error/max"),
        ("hardly moves (rms ", "/truth/corrected_error/rms"),
    ] {
        let [a, b] = quoted_pair(&prose, &mut from, after_text);
        let (ra, rb) = (
            before.pointer(key).unwrap().as_f64().unwrap(),
            after.pointer(key).unwrap().as_f64().unwrap(),
        );
        assert!(
            agrees(a, ra) && agrees(b, rb),
            "ANALOG.md quotes {key} {} → {}; the run gives {ra} → {rb}",
            a.0,
            b.0
        );
    }
}
