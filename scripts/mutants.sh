#!/usr/bin/env bash
# Mutation testing of the estimator core, the recording crate and the daemon's command path:
# a measurement, not part of .ci/run (it takes hours on a 2-core machine).
#
#   scripts/mutants.sh [recording|daemon|estimator [FILE...]|adaptive|all] [extra cargo-mutants args]
#
# Needs cargo-mutants 27.1.0 (`cargo install --locked cargo-mutants --version 27.1.0`).
# Edit this file by replacing it (write a copy, then mv): bash reads a running script as it
# goes. Each target mutates a copy of the tree (never in place), one mutant at a time (`--jobs 1`,
# at nice 10: the machine is shared; never `--jobs 2` here: both jobs would build into the one
# CARGO_TARGET_DIR below, whose artifacts do not depend on the copy's path, and test each
# other's mutants. MUTANTS_SHARD=k/n runs shard k of n, with a build directory and output of
# its own, NAME-shard-k, so two shards may run side by side), and runs only the tests that judge that code (no
# doctests, no benches). It builds in target/mutants-build/TARGET (kept between runs, so only the
# first run compiles the dependencies) and writes cargo-mutants' own output to
# target/mutants/TARGET/mutants.out and a per-file table (caught / missed / unviable /
# timeout) to target/mutants/TARGET/summary.md. The missed mutants of the last run are in
# mutants.out/missed.txt; docs/mutants.md says which are equivalent and why.
set -euo pipefail

want_version="27.1.0"
have_version="$(cargo mutants --version 2>/dev/null | awk '{print $2}')" || true
if [[ "$have_version" != "$want_version" ]]; then
    echo "cargo-mutants $want_version required (found '${have_version:-none}'):" >&2
    echo "  cargo install --locked cargo-mutants --version $want_version" >&2
    exit 2
fi

root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
out_root="$root/target/mutants"

# The property tests run PROPTEST_CASES cases (their seeds are fixed): 64 here unless set,
# a quarter of a development run's, so each mutant is judged by a weaker suite than the
# real one (the caught counts are a lower bound) in a quarter of the time.
export PROPTEST_CASES="${PROPTEST_CASES:-64}"

common=(--jobs 1 --cap-lints true --timeout 300 --build-timeout 900 --no-shuffle)

run() {
    local name="$1"
    shift
    if [[ -n "${MUTANTS_SHARD:-}" ]]; then
        set -- --shard "$MUTANTS_SHARD" "$@"
        name+="-shard-${MUTANTS_SHARD%/*}"
    fi
    mkdir -p "$out_root/$name"
    # One build directory per target, kept between runs: the scratch copies of the tree
    # build there, and two targets may run at once without waiting on each other's lock.
    export CARGO_TARGET_DIR="$root/target/mutants-build/$name"
    # Seeded once from the worktree's own build by hard links (no disk, no copy): the
    # dependencies are then already built; only our crates build from the scratch copy.
    if [[ ! -d "$CARGO_TARGET_DIR/debug" && -d "$root/target/debug/deps" ]]; then
        mkdir -p "$CARGO_TARGET_DIR/debug"
        cp -al "$root/target/debug/deps" "$root/target/debug/build" "$root/target/debug/.fingerprint" \
            "$CARGO_TARGET_DIR/debug/"
    fi
    echo "== $name: cargo mutants $*" >&2
    # cargo-mutants exits non-zero when a mutant is missed; the summary reports it.
    nice -n 10 cargo mutants "${common[@]}" --output "$out_root/$name" "$@" || true
    summarize "$out_root/$name"
}

# The daemon's command path as a diff that "adds" it, for cargo-mutants --in-diff: the whole
# watchdog, and the servo loop's functions that take, wait for, judge and limit a command.
command_path_diff() {
    local f
    for f in daemon/src/command_watchdog.rs daemon/src/servo_loop/command_watchdog.rs; do
        [[ -f "$f" ]] || continue
        diff -u --label "a/$f" --label "b/$f" /dev/null "$f" || true
    done
    for f in daemon/src/servo_loop*.rs daemon/src/servo_loop/*.rs; do
        [[ -f "$f" ]] || continue
        local ranges
        ranges="$(awk '
            /^    (pub(\([a-z]+\))? )?fn (command|limit|answer_same_cycle|await_answer)[<(]/ { s = NR }
            s && /^    }$/ { print s "," NR; s = 0 }
        ' "$f")"
        [[ -n "$ranges" ]] || continue
        local script=""
        local r
        for r in $ranges; do script+="${r}d;"; done
        diff -u --label "a/$f" --label "b/$f" <(sed "$script" "$f") "$f" || true
    done
}

# The per-file table from outcomes.json.
summarize() {
    local dir="$1"
    jq -r '
      [.outcomes[] | select(.scenario != "Baseline")
        | {file: .scenario.Mutant.file, s: .summary}]
      | group_by(.file)
      | (["file", "caught", "missed", "unviable", "timeout"] | @tsv),
        (.[] | [.[0].file,
                ([.[] | select(.s == "CaughtMutant")] | length),
                ([.[] | select(.s == "MissedMutant")] | length),
                ([.[] | select(.s == "Unviable")] | length),
                ([.[] | select(.s == "Timeout")] | length)] | @tsv)
    ' "$dir/mutants.out/outcomes.json" | column -t | tee "$dir/summary.md"
}

# The estimator's behaviour tests: its unit tests and the integration suite without the
# allocation counters (they take most of the crate's test time and judge no value). Given as
# cargo args, so the build of each mutant also leaves out the examples and benches.
estimator_tests=(--cargo-arg=--lib --cargo-arg=--test --cargo-arg=suite
    -- -- --skip no_allocation --skip allocate_nothing)
# MUTANTS_SKIP="NAME..." leaves out more tests (say which, and why, with the figures): a
# test that fails on the unmutated code fails cargo-mutants' baseline, and the run with it.
for skipped in ${MUTANTS_SKIP:-}; do
    estimator_tests+=(--skip "$skipped")
done

target="${1:-all}"
shift || true
case "$target" in
recording | all)
    # Every file of the recording crate, judged by its own tests.
    run recording -p recording "$@" -- --lib --tests
    ;;&
daemon | all)
    # The command watchdog and the servo loop's command path (wherever it lives), judged
    # by the watchdog's unit tests and the control-path tests on the virtual clock. Chosen
    # by a diff, not by -F: cargo-mutants 27.1 applies -F/-E to no "delete field" mutant.
    command_path_diff >"$out_root/command-path.diff"
    run daemon -p daemon --in-diff "$out_root/command-path.diff" \
        "$@" -- --lib --test suite -- command_watchdog command_path
    ;;&
estimator | all)
    # The estimator core: stamp history, fit, cell guard, the estimator. Files named after
    # the target (`scripts/mutants.sh estimator cell_guard history`) narrow the run to them;
    # their output goes to target/mutants/estimator-NAME-NAME.
    files=()
    name=estimator
    while [[ $# -gt 0 && "$1" != -* ]]; do
        files+=(-f "estimator/src/$1.rs")
        name+="-$1"
        shift
    done
    if [[ ${#files[@]} -eq 0 ]]; then
        files=(-f estimator/src/cell_guard.rs -f estimator/src/poly_fit.rs
            -f estimator/src/history.rs -f estimator/src/time_stamp_estimator.rs)
    fi
    run "$name" -p estimator "${files[@]}" "$@" "${estimator_tests[@]}"
    ;;&
adaptive | all)
    # The adaptive selection: candidate scoring and the power sums the fits share.
    run adaptive -p estimator -f estimator/src/selector.rs -f estimator/src/moments.rs \
        "$@" "${estimator_tests[@]}"
    ;;
recording | daemon | estimator) ;;
*)
    echo "usage: $0 [recording|daemon|estimator|adaptive|all] [cargo-mutants args]" >&2
    exit 2
    ;;
esac
