#!/usr/bin/env bash
# Installs a built tree into a fresh prefix and builds examples/cpp against it with
# find_package(clutterfly CONFIG), then checks that the example plans a course to the CSV bytes
# the CLI writes. Run by ctest (test "install_example_cpp") and usable by hand:
#   scripts/check_install.sh BUILD_DIR [WORK_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(realpath "$1")"
work="${2:-$build/install-check}"
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" --component cpp >/dev/null
cmake -S "$here/examples/cpp" -B "$work/example" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/example" >/dev/null
"$work/example/plan_course" forest "$work/example.csv"
"$build/apps/clutterfly" plan forest --quiet --csv "$work/cli.csv" >/dev/null
cmp "$work/example.csv" "$work/cli.csv"
echo "check_install: examples/cpp built against $work/prefix and planned the CLI's CSV"
