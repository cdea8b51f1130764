#!/usr/bin/env bash
# Command 2 of the README: set up, build, run the whole default test suite: the GoogleTest
# binaries, the benchmarks' smoke runs, the Python module's pytest files and examples, and
# examples/cpp built against a fresh install (all registered with ctest, one report).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
"$here/scripts/build.sh"
build="${CLUTTERFLY_BUILD_DIR:-$here/build}"
# One BLAS thread: CSDP and LAPACK inside tests must not oversubscribe the two cores.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
cd "$build"
ctest --output-on-failure --parallel "${CLUTTERFLY_JOBS:-$(nproc)}" -L 'unit|smoke|browser' "$@"
