#!/usr/bin/env bash
# Synthesise every unit with Yosys (generic gates, default parameters) and print one
# parseable line per unit:  <module> cells <N>
# Each unit is its own Yosys run: `read_verilog rtl/<module>.v; hierarchy -libdir rtl
# -top <module>; synth -top <module>; stat`. A unit may consist of several files: the
# modules it instantiates are read from rtl/<submodule>.v (one module per file, named
# after it) and kept as submodules, so N, the last "Number of cells" that stat prints,
# is the design-hierarchy total, every instance counted.
# The units are the rtl/*.v files except the generated ROMs (rtl/*_rom.v), which are parts
# of tex_addr_gen and tex_mapping, synthesised with them and not reported on their own (name one explicitly
# to synthesise it alone). A unit that instantiates others (tex_pipe) counts them too.
#
# The cache and the whole pipeline (tex_cache, tex_pipe) hold 128 Kbit of banks and a
# wide tag stage: their full synthesis takes minutes on this machine, so by default they
# are only elaborated (`hierarchy -check; proc; memory -nomap; check -assert`: Yosys
# accepts the RTL, memories stay RAM macros) and reported as
#   <module> elaborated cells <N>
# `--full` synthesises them as well (memories kept as macros: `synth -run begin:fine`,
# then the fine steps without memory_map).
# After a unit's cells line come, from the same stat:
#   <module> flip-flops <N>                  (synthesised units: the $_*DFF*_ cells)
#   <module> memories <N>                    (when some: RAM macros, $mem_v2 cells)
#   <module> module <submodule> cells <N>    (each submodule, one instance)
# docs/ARCHITECTURE.md sections 9 and 13.7 are rendered from these lines by
# tests/rtl_tools.rs (yosys_synthesises_every_unit).
# Exits non-zero if any run fails.
#
# usage: tools/synth.sh [--full] [module ...]    (default: every unit; any directory)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

full=0
if [ "${1:-}" = "--full" ]; then
  full=1
  shift
fi
ELAB_ONLY=" tex_cache tex_pipe "

if [ "$#" -gt 0 ]; then
  tops=("$@")
else
  shopt -s nullglob
  srcs=(rtl/*.v)
  shopt -u nullglob
  tops=()
  for f in "${srcs[@]}"; do
    m="$(basename "$f" .v)"
    case "$m" in *_rom) continue ;; esac
    tops+=("$m")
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
  label="cells"
  flow="synth -top $top"
  if [[ "$ELAB_ONLY" == *" $top "* ]]; then
    if [ "$full" = 1 ]; then
      flow="synth -top $top -run begin:fine; opt -fast -full; techmap; opt -fast; abc -fast; opt -fast"
    else
      label="elaborated cells"
      flow="hierarchy -check -top $top; proc; opt_clean; memory -nomap; check -assert"
    fi
  fi
  if yosys -q -l "$log" -p "read_verilog rtl/$top.v; hierarchy -libdir rtl -top $top; $flow; tee -q -o $stat stat" \
       >/dev/null 2>&1; then
    cells="$(awk '/Number of cells:/ { n = $NF } END { print n }' "$stat")"
    if [ -n "$cells" ]; then
      echo "$top $label $cells"
      # Sections of stat: one per module ("=== name ===", parametrised names stripped to
      # the module's), then "=== design hierarchy ===" with the totals when there are
      # submodules; the last section is the unit's total.
      awk -v top="$top" -v synth="$([ "$label" = cells ] && echo 1 || echo 0)" '
        /^=== .* ===$/ { sec = $2; sub(/.*\\/, "", sec); if (!(sec in seen)) { seen[sec] = 1; order[++n] = sec } next }
        /Number of cells:/ { cells[sec] = $NF; last = sec }
        $1 ~ /^\$_(DFF|DFFE|SDFF|SDFFE|SDFFCE|ALDFF|ALDFFE|DFFSR|DFFSRE|DLATCH|SR)_/ { ff[sec] += $2 }
        $1 == "$mem_v2" || $1 == "$mem" { mem[sec] += $2 }
        END {
          if (synth) print top " flip-flops " ff[last] + 0
          if (mem[last] > 0) print top " memories " mem[last]
          for (i = 1; i <= n; i++) if (order[i] != top && order[i] != "design" && (order[i] in cells))
            print top " module " order[i] " cells " cells[order[i]]
        }' "$stat"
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
