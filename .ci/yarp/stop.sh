#!/usr/bin/env bash
# Stop the yarpserver that .ci/yarp/start.sh started, by the pid it wrote.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OUT="${DPS_YARP_DIR:-$ROOT/target/yarp}"
PIDFILE="$OUT/yarpserver.pid"

if [[ ! -f "$PIDFILE" ]]; then
    echo "yarp: no $PIDFILE; nothing to stop"
    exit 0
fi
pid="$(cat "$PIDFILE")"
if kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 1 50); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
        kill -9 "$pid"
    fi
    echo "yarp: stopped yarpserver (pid $pid)"
else
    echo "yarp: yarpserver (pid $pid) was not running"
fi
rm -f "$PIDFILE"
