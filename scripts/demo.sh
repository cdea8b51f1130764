#!/usr/bin/env bash
# Command 1 of the README: set up, build, and run the main job (`clutterfly demo`) on the
# built-in strings course. Extra arguments go to `clutterfly demo`.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
# Only the command line: no tests, benchmarks or Python module.
CLUTTERFLY_TARGETS=clutterfly "$here/scripts/build.sh"
build="${CLUTTERFLY_BUILD_DIR:-$here/build}"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
"$build/apps/clutterfly" demo "$@"
