#!/usr/bin/env bash
# Synthesise every unit with Yosys (generic gates, default parameters) and print one
# parseable line per unit:  <module> cells <N>
# Each unit is its own Yosys run: `read_verilog rtl/<module>.v; hierarchy -libdir rtl
# -top <module>; synth -top <module>; stat`. A unit may consist of several files: the
# modules it instantiates are read from rtl/<submodule>.v (one module per file, named
# after it) and kept as submodules, so N, the last "Number of cells" that stat prints,
# is the design-hierarchy total, every instance counted.
# The units are the rtl/*.v files whose module no other rtl/*.v file instantiates; the
# others (e.g. the generated ROMs of tex_addr_gen) are parts of a unit, synthesised with
# it and not reported on their own (name one explicitly to synthesise it alone).
# Exits non-zero if any run fails.
#
# usage: tools/synth.sh [module ...]    (default: every unit in rtl/; any directory)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

# True when module $1 is instantiated (`<module> [#(...)] <instance> (`, at the start of
# a line) by an rtl/*.v file other than its own.
instantiated() {
  local m="$1" f
  for f in rtl/*.v; do
    [ "$f" = "rtl/$m.v" ] && continue
    if grep -Eq "^[[:space:]]*$m([[:space:]]+|[[:space:]]*#)([A-Za-z_\\#(]|\$)" "$f"; then
      return 0
    fi
  done
  return 1
}

if [ "$#" -gt 0 ]; then
  tops=("$@")
else
  shopt -s nullglob
  srcs=(rtl/*.v)
  shopt -u nullglob
  tops=()
  for f in "${srcs[@]}"; do
    m="$(basename "$f" .v)"
    instantiated "$m" || tops+=("$m")
  done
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
  if yosys -q -l "$log" -p "read_verilog rtl/$top.v; hierarchy -libdir rtl -top $top; synth -top $top; tee -q -o $stat stat" \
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
