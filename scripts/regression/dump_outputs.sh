#!/usr/bin/env bash
# Plans the four built-in courses and N seeded random fields with one clutterfly binary and keeps
# every output: trajectory JSON, regions JSON, the --json summary and the exit code.
# Compare two such folders (two builds, before and after a change) with compare_outputs.py.
#
# usage: scripts/regression/dump_outputs.sh CLUTTERFLY_BINARY OUT_DIR [N=100]
set -uo pipefail
bin="$(realpath "$1")"; out="$2"; n="${3:-100}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$out/fields"
python3 "$here/make_fields.py" "$out/fields" "$n" 1
# Relative paths only, so that the outputs of two folders can be compared byte for byte.
cd "$out"
envs=(forest walls poles11 strings)
for f in fields/*.yaml; do envs+=("$f"); done
for env in "${envs[@]}"; do
  name="$(basename "$env" .yaml)"
  "$bin" plan "$env" --quiet --json --time-limit 60 --out "$name.traj.json" \
    > "$name.plan.stdout" 2> "$name.plan.stderr"
  echo $? > "$name.plan.rc"
  "$bin" regions "$env" --quiet --json -o "$name.regions.json" \
    > "$name.regions.stdout" 2> "$name.regions.stderr"
  echo $? > "$name.regions.rc"
done
echo "dump_outputs: $((${#envs[@]})) environments into $out"
