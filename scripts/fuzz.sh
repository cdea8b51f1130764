#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, docs/fuzzing.md) with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer in ${CLUTTERFLY_FUZZ_BUILD_DIR:-build-fuzz}, then runs each for
# SECONDS (default 60) on a copy of its seed corpus (fuzz/corpus/<target>, grown in
# fuzz/corpus-run/<target>). Crashing inputs land in fuzz/corpus-run/artifacts/<target>/.
#
#   scripts/fuzz.sh [--make-corpus] [--parallel] [SECONDS] [TARGET ...]   e.g. scripts/fuzz.sh 600
#
# --parallel runs every target at once (each for SECONDS of wall time, at nice 19) instead of
# one after the other.
#
# Exit status: 0 if no target found anything, 1 otherwise (the summary names them).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CLUTTERFLY_FUZZ_BUILD_DIR:-$here/build-fuzz}"
jobs="${CLUTTERFLY_JOBS:-$(nproc)}"
make_corpus=0
parallel=0
while [ $# -gt 0 ]; do
  case "$1" in
    --make-corpus) make_corpus=1; shift ;;
    --parallel) parallel=1; shift ;;
    *) break ;;
  esac
done
seconds="${1:-60}"
if [ $# -gt 0 ]; then shift; fi
# libFuzzer reads -max_total_time=0 as "no limit": a 0 (or a typo) would fuzz forever.
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "fuzz.sh: SECONDS is '$seconds'; expected a whole number of seconds >= 1" >&2
  exit 2
fi

# -O1 as libFuzzer recommends (fast to build, fast enough to run); build type "Fuzz" adds nothing.
flags="-O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# CLUTTERFLY_FUZZ_NO_BUILD=1 runs the targets already built.
if [ "${CLUTTERFLY_FUZZ_NO_BUILD:-0}" != 1 ]; then
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Fuzz \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DCLUTTERFLY_BUILD_FUZZERS=ON -DCLUTTERFLY_BUILD_TESTS=OFF -DCLUTTERFLY_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target clutterfly_fuzzers --parallel "$jobs"
fi

if [ "$make_corpus" = 1 ]; then
  cmake --build "$build" --target fuzz_make_corpus --parallel "$jobs"
  "$build/fuzz/fuzz_make_corpus" "$here/fuzz/corpus"
fi

if [ $# -gt 0 ]; then
  targets=("$@")
else
  targets=()
  for exe in "$build"/fuzz/fuzz_*; do
    name="$(basename "$exe")"
    [ "$name" = fuzz_make_corpus ] && continue
    targets+=("$name")
  done
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Runs one target; returns non-zero on a finding.
run_target() {
  local target="$1" short="${1#fuzz_}"
  local seed="$here/fuzz/corpus/$short" run="$here/fuzz/corpus-run/$short"
  local artifacts="$here/fuzz/corpus-run/artifacts/$short/" log="$here/fuzz/corpus-run/$short.log"
  mkdir -p "$run" "$artifacts" "$seed"
  local dict=()
  case "$short" in
    yaml_environment|vehicle_yaml|urdf_environment|sdf_environment|trajectory_json|regions_json) dict=(-dict="$here/fuzz/dict/$short.dict") ;;
    crazyswarm_csv|sampled_csv) dict=(-dict="$here/fuzz/dict/csv.dict") ;;
  esac
  echo "fuzz: $target for ${seconds}s (log $log)" >&2
  if nice -n 19 "$build/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts" "${dict[@]}" \
       "$run" "$seed" >"$log" 2>&1; then
    echo "fuzz: $target: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') runs in ${seconds}s, no finding" >&2
  else
    echo "fuzz: $target: FINDING (see $log and $artifacts)" >&2
    return 1
  fi
}

failed=()
if [ "$parallel" = 1 ]; then
  pids=()
  for target in "${targets[@]}"; do
    run_target "$target" &
    pids+=($!)
  done
  for i in "${!pids[@]}"; do
    wait "${pids[$i]}" || failed+=("${targets[$i]}")
  done
else
  for target in "${targets[@]}"; do
    run_target "$target" || failed+=("$target")
  done
fi
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]}" >&2
  exit 1
fi
