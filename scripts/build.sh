#!/usr/bin/env bash
# Configures and builds clutterfly (Release) into ${CLUTTERFLY_BUILD_DIR:-build}.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CLUTTERFLY_BUILD_DIR:-$here/build}"
jobs="${CLUTTERFLY_JOBS:-$(nproc)}"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" --parallel "$jobs"
