#!/bin/sh
# The control path's figures (README, "Latency and the control path"): the daemon on the
# sim backend with the demo's motor, SCHED_FIFO 80 on CPU 1, memory locked; `stampctl
# latency --compare-cyclictest` at SCHED_FIFO 70 on CPU 0 (cyclictest beside it at the
# daemon's interval, priority and CPU); then `stampctl status --json` for the daemon's
# overruns and command counts. Prints the machine's load, the latency JSON and the status
# JSON, one per line. Run after `cargo build --release -p daemon -p client-lib --bins`.
#
#   scripts/control-path.sh RATE_HZ SAME_CYCLE CYCLES [SPIN_US]
#   scripts/control-path.sh 1000 true 13000
set -eu
RATE=${1:?rate in Hz}
SAME=${2:?same_cycle: true or false}
CYCLES=${3:?cycles to measure}
SPIN=${4:-0}
BIN=${BIN:-target/release}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
# On tmpfs: iceoryx2 fsyncs its service files, which a loaded disk makes take seconds.
W=$(mktemp -d /dev/shm/stampd-ctlpath.XXXXXX)
cat > "$W/stampd.toml" <<TOML
[loop]
rate_hz = $RATE
stats_every = 100
same_cycle = $SAME
spin_us = $SPIN
[realtime]
priority = 80
cpu = 1
require = true
[device]
backend = "sim"
scenario = "$ROOT/hw-sim/scenarios/demo-motor.toml"
[ipc]
prefix = "stampd/ctlpath"
root = "$W/iox"
TOML
"$BIN/stampd" -c "$W/stampd.toml" 2> "$W/stampd.err" &
DAEMON=$!
trap 'kill -TERM "$DAEMON" 2>/dev/null || true' EXIT
i=0
until "$BIN/stampctl" status --prefix stampd/ctlpath --ipc-root "$W/iox" > /dev/null; do
    i=$((i + 1)); [ "$i" -lt 50 ] || { cat "$W/stampd.err" >&2; exit 1; }; sleep 0.2
done
echo "uptime: $(uptime)"
taskset -c 0 chrt -f 70 "$BIN/stampctl" latency --prefix stampd/ctlpath --ipc-root "$W/iox" \
    --cycles "$CYCLES" --compare-cyclictest --priority 80 --cpu 1 --out "$W/lat" --json
"$BIN/stampctl" status --prefix stampd/ctlpath --ipc-root "$W/iox" --json
echo "uptime: $(uptime)"
echo "files: $W"
