#!/usr/bin/env bash
# Regenerates bench/results/courses.md (the paper's table on the four courses, issue 7) with
# `clutterfly bench`, then BENCHMARKS.md. Extra arguments go to `clutterfly bench`.
#   scripts/bench_table.sh                  # default: 3 planning runs, 4 flights per course
#   scripts/bench_table.sh --repeat 5 --runs 8
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CLUTTERFLY_BUILD_DIR:-$here/build}"
cli="$build/apps/clutterfly"
[ -x "$cli" ] || { echo "bench_table: $cli not built (run scripts/build.sh)" >&2; exit 2; }
out="$here/bench/results/courses.md"
tmp="$(mktemp "$out.XXXXXX")"
trap 'rm -f "$tmp"' EXIT
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
load="$(cut -d' ' -f1-3 /proc/loadavg)"
table="$("$cli" bench --quiet "$@")"
{
  echo "# The paper's table on the four courses"
  echo
  echo "Command: \`scripts/bench_table.sh $*\` (runs \`clutterfly bench --quiet $*\`)."
  echo "Machine: $(nproc --all)-core $(. /etc/os-release && echo "$PRETTY_NAME") VM, $(uname -m), load average before the run $load; $(date -u +%Y-%m-%d)."
  echo
  echo "Times are medians of the planning runs, wall clock, in milliseconds. Tracking error and"
  echo "clearance are the worst over the seeded closed-loop flights at the planned timing (peak"
  echo "speed as given, default 1 m/s); clearance is from the vehicle's sphere to the true (not"
  echo "inflated) obstacles. The maximum speed is the fastest uniform retiming at which every run"
  echo "stays within the error bound, unsaturated and without contact (\`clutterfly maxspeed\`)."
  echo "The paper (Landry et al. 2016, Mosek) reports planning of about 10 minutes for the strings"
  echo "course and tracking within about 10 cm."
  echo
  echo "$table"
} > "$tmp"
mv "$tmp" "$out"
trap - EXIT
"$here/scripts/collect_benchmarks.sh"
echo "wrote $out and BENCHMARKS.md"
