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

# SDFormat through the installed plugin (environment/sdf_plugin.h): the example opens
# <prefix>/<libdir>/libclutterfly_sdformat.so (its RUNPATH, from the installed package), and the
# Python component its own copy beside the extension.
cat > "$work/box.sdf" <<'SDF'
<?xml version="1.0"?>
<sdf version="1.8"><model name="m"><static>true</static><link name="l"><collision name="c">
<geometry><box><size>0.1 0.1 0.1</size></box></geometry></collision></link></model></sdf>
SDF
LD_DEBUG=files "$work/example/plan_course" "$work/box.sdf" >/dev/null 2>"$work/sdf.log"
grep -q "file=$work/prefix/.*/libclutterfly_sdformat.so" "$work/sdf.log" ||
  { grep -i sdformat "$work/sdf.log" >&2; echo "check_install: the example did not open the installed plugin" >&2; exit 1; }
if [[ -d "$build/python/clutterfly" ]]; then
  cmake --install "$build" --prefix "$work/prefix" --component python >/dev/null
  site="$(find "$work/prefix" -path '*site-packages/clutterfly/__init__.py' -printf '%h\n' | head -1)"
  site_packages="$(dirname "$site")"
  LD_DEBUG=files PYTHONPATH="$site_packages" /usr/bin/python3 -c \
    "import sys, clutterfly; print(len(clutterfly.load_environment(sys.argv[1]).obstacles))" \
    "$work/box.sdf" >"$work/py.out" 2>"$work/py.log"
  grep -qx 1 "$work/py.out" && grep -q "file=$site/libclutterfly_sdformat.so" "$work/py.log" ||
    { cat "$work/py.out" >&2; grep -i sdformat "$work/py.log" >&2
      echo "check_install: the installed Python module did not read an SDFormat file through its plugin" >&2; exit 1; }
  echo "check_install: SDFormat read through the installed plugins (examples/cpp and the Python module)"
else
  echo "check_install: SDFormat read through the installed plugin (examples/cpp)"
fi
