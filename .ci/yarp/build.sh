#!/usr/bin/env bash
# Build the real `yarpserver` and `yarp` tools (YARP 3.5, from the PyPI source package
# `yarp-middleware`) for the live YARP tests. Idempotent: everything is cached under
# target/yarp/, and a second run that finds both binaries does nothing.
#
#   bash .ci/yarp/build.sh        # prints the folder holding bin/yarpserver and bin/yarp
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OUT="${DPS_YARP_DIR:-$ROOT/target/yarp}"
BIN="$OUT/build/bin"
mkdir -p "$OUT"

if [[ -x "$BIN/yarpserver" && -x "$BIN/yarp" ]]; then
    echo "yarp: already built in $BIN"
    exit 0
fi

start=$(date +%s)

# System packages YARP needs (no-op when present).
need=()
for pkg in cmake ycm-cmake-modules libace-dev libsqlite3-dev libedit-dev g++ make; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if ((${#need[@]})); then
    echo "yarp: installing ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq "${need[@]}" >/dev/null
fi

# The source: the sdist of `yarp-middleware` is YARP's own source tree.
if [[ ! -f "$OUT/src/CMakeLists.txt" ]]; then
    mkdir -p "$OUT/dl"
    if ! ls "$OUT"/dl/yarp[-_]middleware-*.tar.gz >/dev/null 2>&1; then
        # `--no-binary yarp-middleware` fetches the sdist; pip still prepares its metadata, for
        # which it installs the (binary) build requirements in an isolated environment.
        python3 -m pip download --quiet --no-deps --no-binary yarp-middleware \
            -d "$OUT/dl" 'yarp-middleware==3.5.*'
    fi
    tarball=$(ls "$OUT"/dl/yarp[-_]middleware-*.tar.gz | head -n1)
    rm -rf "$OUT/src.tmp" && mkdir -p "$OUT/src.tmp"
    tar -xzf "$tarball" -C "$OUT/src.tmp"
    top=$(find "$OUT/src.tmp" -mindepth 1 -maxdepth 1 -type d | head -n1)
    rm -rf "$OUT/src" && mv "$top" "$OUT/src" && rm -rf "$OUT/src.tmp"
fi

cmake -S "$OUT/src" -B "$OUT/build" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS="-include utility -include iterator" \
    -DYARP_COMPILE_GUIS=OFF -DYARP_COMPILE_BINDINGS=OFF -DYARP_COMPILE_TESTS=OFF \
    -DYARP_COMPILE_EXAMPLES=OFF -DYARP_COMPILE_UNMAINTAINED=OFF -DYARP_COMPILE_CARRIER_PLUGINS=OFF \
    -DYARP_COMPILE_DEVICE_PLUGINS=OFF -DYARP_COMPILE_PORTMONITOR_PLUGINS=OFF \
    -DYARP_COMPILE_libYARP_math=OFF -DYARP_COMPILE_libYARP_robotinterface=OFF \
    -DYARP_COMPILE_yarprobotinterface=OFF -DYARP_COMPILE_yarpmanager-console=OFF \
    -DYARP_COMPILE_yarpdatadumper=OFF -DYARP_COMPILE_RobotTestingFramework_ADDONS=OFF \
    -DYARP_USE_Eigen3=OFF -DYARP_USE_SWIG=OFF >"$OUT/cmake.log" 2>&1 ||
    { tail -n 40 "$OUT/cmake.log"; exit 1; }
cmake --build "$OUT/build" --target yarpserver yarp -j2 >"$OUT/make.log" 2>&1 ||
    { tail -n 40 "$OUT/make.log"; exit 1; }

echo "yarp: built in $BIN in $(($(date +%s) - start)) s"
