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

# The loader plugins as installed (environment/plugin_loader.h): the example opens
# <prefix>/<libdir>/libclutterfly_sdformat.so and libclutterfly_assimp.so (its RUNPATH, from the
# installed package), the Python component its own copies beside the extension.
cat > "$work/box.sdf" <<'SDF'
<?xml version="1.0"?>
<sdf version="1.8"><model name="m"><static>true</static><link name="l"><collision name="c">
<geometry><box><size>0.1 0.1 0.1</size></box></geometry></collision></link></model></sdf>
SDF
mesh="$here/data/meshes/ell.obj"
for input in "$work/box.sdf:sdformat" "$mesh:assimp"; do
  file="${input%:*}" plugin="libclutterfly_${input##*:}.so"
  LD_DEBUG=files "$work/example/plan_course" "$file" >/dev/null 2>"$work/plugin.log"
  grep -q "file=$work/prefix/.*/$plugin" "$work/plugin.log" ||
    { grep -i "${input##*:}" "$work/plugin.log" >&2; echo "check_install: $file: the example did not open the installed $plugin" >&2; exit 1; }
done
if [[ -d "$build/python/clutterfly" ]]; then
  cmake --install "$build" --prefix "$work/prefix" --component python >/dev/null
  site="$(find "$work/prefix" -path '*site-packages/clutterfly/__init__.py' -printf '%h\n' | head -1)"
  site_packages="$(dirname "$site")"
  LD_DEBUG=files PYTHONPATH="$site_packages" /usr/bin/python3 -c \
    "import sys, clutterfly; print(*(len(clutterfly.load_environment(f).obstacles) > 0 for f in sys.argv[1:]))" \
    "$work/box.sdf" "$mesh" >"$work/py.out" 2>"$work/py.log"
  grep -qx "True True" "$work/py.out" && grep -q "file=$site/libclutterfly_sdformat.so" "$work/py.log" &&
    grep -q "file=$site/libclutterfly_assimp.so" "$work/py.log" ||
    { cat "$work/py.out" >&2; grep -i -E "sdformat|assimp" "$work/py.log" >&2
      echo "check_install: the installed Python module did not read SDFormat and a mesh through its plugins" >&2; exit 1; }
  echo "check_install: SDFormat and a mesh read through the installed plugins (examples/cpp and the Python module)"
else
  echo "check_install: SDFormat and a mesh read through the installed plugins (examples/cpp)"
fi
