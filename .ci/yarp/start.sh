#!/usr/bin/env bash
# Start the real `yarpserver` (built by .ci/yarp/build.sh) on loopback for the live YARP tests.
#
# Everything YARP writes (HOME, YARP_CONFIG_HOME, YARP_DATA_HOME, YARP_CACHE_HOME, its database
# and log) stays under target/yarp/, never in the user's home. The address goes to
# target/yarp/conf/yarp.conf, where the tests and `dps` find it with
#   export YARP_CONFIG_HOME=$PWD/target/yarp/conf
# The pid goes to target/yarp/yarpserver.pid for .ci/yarp/stop.sh. A server already started by
# this script is reused. DPS_YARP_PORT picks another socket port (default 10000).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OUT="${DPS_YARP_DIR:-$ROOT/target/yarp}"
BIN="$OUT/build/bin"
PORT="${DPS_YARP_PORT:-10000}"
PIDFILE="$OUT/yarpserver.pid"

if [[ ! -x "$BIN/yarpserver" ]]; then
    echo "yarp: $BIN/yarpserver is missing; run .ci/yarp/build.sh first" >&2
    exit 1
fi

export YARP_IP=127.0.0.1 # register on loopback, not the first network interface
export HOME="$OUT/home"
export YARP_CONFIG_HOME="$OUT/conf"
export YARP_DATA_HOME="$OUT/data"
export YARP_CACHE_HOME="$OUT/cache"
mkdir -p "$HOME" "$YARP_CONFIG_HOME" "$YARP_DATA_HOME" "$YARP_CACHE_HOME"

answers() {
    # a name-server query over the text carrier; true once the server replies
    timeout 2 bash -c "exec 3<>/dev/tcp/127.0.0.1/$PORT && printf 'CONNECT probe\nd\nquery /root\nq\n' >&3 && grep -q 'registration name /root' <&3" 2>/dev/null
}

if [[ -f "$PIDFILE" ]] && kill -0 "$(cat "$PIDFILE")" 2>/dev/null && answers; then
    echo "yarp: yarpserver already running (pid $(cat "$PIDFILE")) on 127.0.0.1:$PORT"
    exit 0
fi

printf '127.0.0.1 %s yarp\n' "$PORT" >"$YARP_CONFIG_HOME/yarp.conf"
rm -f "$OUT/ports.db" "$OUT/subs.db"
setsid "$BIN/yarpserver" --ip 127.0.0.1 --socket "$PORT" --read \
    --portdb "$OUT/ports.db" --subdb "$OUT/subs.db" \
    >"$OUT/yarpserver.log" 2>&1 </dev/null &
echo $! >"$PIDFILE"

for _ in $(seq 1 100); do
    if answers; then
        echo "yarp: yarpserver (pid $(cat "$PIDFILE")) answers on 127.0.0.1:$PORT; YARP_CONFIG_HOME=$YARP_CONFIG_HOME"
        exit 0
    fi
    if ! kill -0 "$(cat "$PIDFILE")" 2>/dev/null; then
        echo "yarp: yarpserver exited; its log:" >&2
        tail -n 30 "$OUT/yarpserver.log" >&2
        exit 1
    fi
    sleep 0.1
done
echo "yarp: yarpserver did not answer within 10 s; its log:" >&2
tail -n 30 "$OUT/yarpserver.log" >&2
exit 1
