#!/bin/sh
# The logger at 10 kHz for 10 minutes with the other core loaded (README, "The logger at
# 10 kHz for 10 minutes"). BIN: the release binaries; SECONDS_: the duration, s.
set -eu
BIN=${BIN:-target/release}
SECONDS_=${SECONDS_:-600}
W=$(mktemp -d /tmp/stampd-log10k.XXXXXX)
cat > "$W/stampd.toml" <<TOML
[loop]
rate_hz = 10000.0
stats_every = 1000
[realtime]
priority = 80
cpu = 0
require = true
[ipc]
prefix = "stampd/log10k"
root = "$W/iox"
TOML
"$BIN/stampd" -c "$W/stampd.toml" 2> "$W/stampd.err" &
DAEMON=$!
sleep 3
# The other core: a busy loop pinned to CPU 1, beside whatever else runs there.
taskset -c 1 sh -c 'while :; do :; done' &
LOAD=$!
"$BIN/stampctl" log --prefix stampd/log10k --ipc-root "$W/iox" --out "$W/rec" \
    --duration "$SECONDS_" --json > "$W/log.json" 2> "$W/log.err"
"$BIN/stampctl" status --prefix stampd/log10k --ipc-root "$W/iox" --json > "$W/status.json" || true
kill "$LOAD"
kill -TERM "$DAEMON"; wait "$DAEMON" || true
echo "$W"
cat "$W/log.json"
