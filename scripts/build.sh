#!/usr/bin/env bash
# Configures and builds clutterfly (Release) into ${CLUTTERFLY_BUILD_DIR:-build}: everything, or
# only the targets named in CLUTTERFLY_TARGETS (space-separated, e.g. "clutterfly").
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CLUTTERFLY_BUILD_DIR:-$here/build}"
jobs="${CLUTTERFLY_JOBS:-$(nproc)}"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
targets=()
for t in ${CLUTTERFLY_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build" --parallel "$jobs" "${targets[@]}"
