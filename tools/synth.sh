#!/usr/bin/env bash
# Synthesise every unit with Yosys (generic gates, default parameters) and print one
# parseable line per unit:  <module> cells <N>
# Each unit is its own Yosys run on its own file (one module per file, named after it):
# `read_verilog rtl/<module>.v; synth -top <module>; stat`. N is the last "Number of
# cells" that stat prints (the design-hierarchy total should a unit ever have submodules).
# Exits non-zero if any run fails.
#
# usage: tools/synth.sh [module ...]    (default: one unit per rtl/*.v; any directory)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

if [ "$#" -gt 0 ]; then
  tops=("$@")
else
  shopt -s nullglob
  srcs=(rtl/*.v)
  shopt -u nullglob
  tops=()
  for f in "${srcs[@]}"; do tops+=("$(basename "$f" .v)"); done
fi
if [ "${#tops[@]}" -eq 0 ]; then
  echo "synth: no rtl/*.v files" >&2
  exit 1
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

status=0
for top in "${tops[@]}"; do
  log="$tmp/$top.log"
  stat="$tmp/$top.stat"
  if [ ! -f "rtl/$top.v" ]; then
    echo "$top synth FAILED (no rtl/$top.v)"
    status=1
    continue
  fi
  if yosys -q -l "$log" -p "read_verilog rtl/$top.v; synth -top $top; tee -q -o $stat stat" \
       >/dev/null 2>&1; then
    cells="$(awk '/Number of cells:/ { n = $NF } END { print n }' "$stat")"
    if [ -n "$cells" ]; then
      echo "$top cells $cells"
    else
      echo "$top synth FAILED (no cell count)"
      status=1
    fi
  else
    echo "$top synth FAILED"
    grep -E "ERROR|Error" "$log" | head -20 || true
    status=1
  fi
done
exit "$status"
