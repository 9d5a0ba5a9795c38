#!/bin/sh
# The servo loop's own publish cost per cycle against the number of estimate subscribers
# (README, "The loop's cycle cost at its period"): `ipc/examples/cycle_cost.rs` at
# SCHED_FIFO 80 (the loop on CPU 1, its relay one priority below on RELAY_CPU, the clients
# on CPU 0), 1, 4 and 16 subscribers, spinning and waiting, at each period, the runs
# alternated REPS times so that the machine's load moves all of them alike. Prints the
# load and any other real-time task at the loop's priority before each round, and each
# run's figures. Run after
# `cargo build --release -p ipc --example cycle_cost`.
#
#   scripts/cycle-cost.sh [REPS [RELAY_CPU [PERIODS_US]]]
#   scripts/cycle-cost.sh 2 1 "1000 100"
set -eu
REPS=${1:-2}
RELAY_CPU=${2:-1}
PERIODS=${3:-1000 100}
BIN=${BIN:-target/release/examples/cycle_cost}
for rep in $(seq "$REPS"); do
    echo "round $rep: $(uptime)"
    # Another SCHED_FIFO task at the loop's priority on its CPU delays the loop's wake-ups
    # (each run prints how many cycles woke a period late): name any, to judge the round.
    echo "other FIFO tasks at 80 or more: $(ps -eLo cls=,rtprio=,psr=,comm= | awk '$1 == "FF" && $2 >= 80 && $2 < 99 { printf "%s (CPU %s) ", $4, $3 }')"
    for period in $PERIODS; do
        # 5 s a run: 5000 cycles at 1 kHz, 50 000 at 10 kHz.
        cycles=$((5000000 / period))
        for mode in "" --wait; do
            for subscribers in 1 4 16; do
                chrt -f 80 timeout 120 "$BIN" --period-us "$period" --cycles "$cycles" \
                    --subscribers "$subscribers" --relay-cpu "$RELAY_CPU" $mode
            done
        done
    done
done
