#!/usr/bin/env bash
# Installs every Debian package (and npm package for the report) that clutterfly needs.
# Idempotent and non-interactive: packages already present are skipped.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(
  build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libqhull-dev libqhull-r8.0 libyaml-cpp-dev liburdfdom-dev liburdfdom-headers-dev
  nlohmann-json3-dev libcli11-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  libompl-dev libfcl-dev libccd-dev
  libsdp-dev libdsdp-dev coinor-libbonmin-dev coinor-libipopt-dev
  libceres-dev
  libsdformat-dev
  libassimp-dev zlib1g-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-venv python3-matplotlib
)
# Node.js and npm: only when the machine has none (some images ship a newer one).
if ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi
# Headless browser for the report test (ctest label "browser") and libpng to read its screenshot.
packages+=(chromium chromium-driver libpng-dev)
# OMPL's pkg-config file links boost's dev symlinks (libompl-dev does not pull them in);
# clang and libFuzzer for the fuzz targets (scripts/fuzz.sh).
# OctoMap: the oracle of the .bt/.ot reader's tests and the writer of the benchmark's building map.
packages+=(liboctomap-dev)
packages+=(libboost-serialization-dev libboost-filesystem-dev libboost-system-dev clang libclang-rt-14-dev)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Front-end packages for the HTML report (inlined at report time).
if [ ! -f "$here/report_assets/node_modules/three/build/three.module.js" ] || \
   [ ! -f "$here/report_assets/node_modules/plotly.js-dist-min/plotly.min.js" ]; then
  echo "setup: installing report front-end packages (npm)" >&2
  (cd "$here/report_assets" && npm ci --no-audit --no-fund --loglevel=error 2>/dev/null || \
     npm install --no-audit --no-fund --loglevel=error)
fi
