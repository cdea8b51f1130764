#!/usr/bin/env bash
# Rebuilds BENCHMARKS.md from the per-area result files in bench/results/ (each written by the
# benchmark runs it describes, with its command and machine).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$here/BENCHMARKS.md"
tmp="$(mktemp "$here/.BENCHMARKS.md.XXXXXX")"
{
  echo "# Benchmarks"
  echo
  echo "Measured figures, each section with the command that produced it and the machine it ran"
  echo "on. Speed is quoted as ratios against a baseline measured in the same run where one"
  echo "exists: these 2-core machines are noisy (several sections were measured while the team"
  echo "was compiling; they say so and quote CPU time). Regenerate this file with"
  echo "\`scripts/collect_benchmarks.sh\` after re-running the commands of a section."
  echo
  for f in "$here"/bench/results/*.md; do
    echo "- [$(head -1 "$f" | sed 's/^# *//')](#$(basename "$f" .md))"
  done
  echo
  for f in "$here"/bench/results/*.md; do
    echo "<a id=\"$(basename "$f" .md)\"></a>"
    echo
    sed 's/^#/##/' "$f"
    echo
  done
} > "$tmp"
mv "$tmp" "$out"
