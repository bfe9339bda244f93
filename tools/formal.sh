#!/usr/bin/env bash
# Formal proofs of the handshakes of the five units (docs/ARCHITECTURE.md, "Formal proofs
# of the handshakes"). For each unit, Yosys (open front end: `read_verilog -formal`,
# immediate assert/assume/cover in always blocks) builds one model from
# rtl/formal/<unit>_props.sv, a wrapper that instantiates the unit and states the
# environment (assumptions) and the properties (assertions), and rtl/<unit>.v; then
# yosys-smtbmc with z3 runs three checks on it, in parallel:
#   base       BMC from reset, B steps (`yosys-smtbmc -s z3 -t B`): no assertion fails
#              in the first B cycles;
#   induction  k-induction step, k steps (`yosys-smtbmc -s z3 -i -t k`): k consecutive
#              cycles satisfying every assertion are followed by one that does too.
#              With the base case (B >= k) this proves the assertions in every
#              reachable state;
#   cover      (`yosys-smtbmc -s z3 -c -t C`): every cover statement is reached within C
#              cycles, so the assumptions are not vacuous.
# A unit passes when all three pass.
#
# The model: the RTL is read with FORMAL defined; the `ifdef FORMAL` block at the end of
# a unit only names internal registers for the wrapper (`(* hierconn, keep *)` wires,
# joined to the wrapper's `dut.f_*` wires when `flatten` inlines the unit; no logic).
# Checks in clocked always blocks take effect in their own cycle (`chformal -early`:
# Yosys otherwise delays them by a flip-flop, and an assumption would not constrain the
# last cycle of a trace). Asynchronous resets become synchronous ones sampled with the
# clock (`async2sync`: the reset values are visible in the cycle rst_ni is low). Logic no
# property reads (the cache's data banks) is removed; the model is bit-blasted to an
# and-inverter graph (`techmap; abc -g AND`), which z3 solves several times faster than
# the word-level one. For tex_addr_gen the datapath is cut first: every cell of the unit
# outside the input cone of its valid and tag registers (the f_valid, f_tag taps), other
# than flip-flops, is replaced by a free input (`cutpoint`), so each data register loads an
# arbitrary value when its stage's enable is set and holds otherwise. Every behaviour of
# the real unit is one of the cut model's, so what holds for the cut model holds for the
# unit; the properties read the data registers only for "held while stalled".
#
# Output per unit in <out>/<unit>/: model.smt2, yosys.log, base.log, induction.log,
# cover.log and, when base or induction fails, its counterexample trace base.vcd or
# induction.vcd (`--dump-vcd`; view with gtkwave). One line per unit on stdout:
#   <unit> PASSED k-induction k=K, base case B steps, covers reached within C (Ts)
#   <unit> FAILED base case (B steps): <what failed> counterexample <dir>/base.vcd
# Exits non-zero when a check fails, and when yosys, yosys-smtbmc or z3 is missing (one
# line naming what is missing).
#
# usage: tools/formal.sh [--rtl DIR] [--out DIR] [--only CHECK[,CHECK]] [--depth B] [--deep]
#                        [--set P=V ...] [unit ...]
#   --rtl DIR     read the units' RTL from DIR instead of rtl/ (the wrappers stay
#                 rtl/formal/*_props.sv): how tests/formal.rs shows that broken copies fail
#   --out DIR     results under DIR/<unit>/ (default target/formal)
#   --only CHECKS run only these checks (a comma-separated list of base, induction, cover)
#   --depth B     the base case's depth, instead of the unit's
#   --deep        also the deep covers (FORMAL_DEEP_COVER: the cache's pop after a fill)
#   --set P=V     a wrapper parameter (e.g. --set POLICY=1 for the cache's FIFO policy)
#   unit          any of tex_trilinear tex_contour tex_addr_gen tex_fetch tex_cache tex_mapping
#                 (default: all five, one after the other)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
repo="$(pwd)"

rtl="$repo/rtl"
out="$repo/target/formal"
only=""
depth=""
deep=0
params=""
while [ "$#" -gt 0 ]; do
  case "$1" in
    --set) params="$params -set ${2%%=*} ${2#*=}"; shift 2 ;;
    --deep) deep=1; shift ;;
    --rtl) rtl="$(cd "$2" && pwd)"; shift 2 ;;
    --out) mkdir -p "$2"; out="$(cd "$2" && pwd)"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --depth) depth="$2"; shift 2 ;;
    --) shift; break ;;
    -*) echo "formal: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
for c in ${only//,/ }; do
  case "$c" in base|induction|cover) ;; *) echo "formal: --only takes base, induction, cover (comma-separated), not $c" >&2; exit 2 ;; esac
done

missing=()
for tool in yosys yosys-smtbmc z3; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "formal: missing ${missing[*]} (Debian: apt-get install -y yosys z3; tools/test.sh installs them as root)" >&2
  exit 1
fi

# unit -> "K B C D files...": induction depth K, base-case depth B (>= K), cover depth C
# (D with --deep), the RTL files (relative to --rtl). docs/ARCHITECTURE.md section 14 says why.
declare -A plan=(
  [tex_trilinear]="1 12 16 16 tex_trilinear.v"
  [tex_contour]="1 12 16 16 tex_contour.v"
  [tex_addr_gen]="1 12 16 16 tex_addr_gen.v tex_addr_gen_recip_rom.v tex_addr_gen_log2_rom.v"
  [tex_fetch]="1 8 10 10 tex_fetch.v"
  [tex_cache]="1 2 5 8 tex_cache.v"
  [tex_mapping]="1 12 16 16 tex_mapping.v tex_mapping_rom.v"
)
# Units whose datapath is cut (see above): unit -> its module.
declare -A cut=(
  [tex_addr_gen]=tex_addr_gen
  [tex_mapping]=tex_mapping
)
order=(tex_trilinear tex_contour tex_addr_gen tex_fetch tex_cache tex_mapping)

if [ "$#" -gt 0 ]; then units=("$@"); else units=("${order[@]}"); fi

now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

# check <name> <yosys-smtbmc options...>: one run in the background, its log
# $dir/<name>.log, its pid in pids[<name>].
declare -A pids
check() {
  local name="$1"
  shift
  yosys-smtbmc -s z3 --unroll --noprogress "$@" "$dir/model.smt2" >"$dir/$name.log" 2>&1 &
  pids[$name]=$!
}
# What a failed check's log says failed, on one line: each failed assertion (or unreached
# cover) as its source line, file:line: text (Yosys's location ends on the statement's
# line), else the log's error lines.
why() {
  local l loc file line any=0
  while IFS= read -r l; do
    loc="$(sed -n 's/.* at \([^ ]*\) (.*/\1/p; s/.*Assert failed in [^:]*: \([^ ]*\) (.*/\1/p' <<<"$l" | head -1)"
    file="${loc%%:*}"
    line="$(sed -n 's/.*-\([0-9]*\)\.[0-9]*$/\1/p' <<<"$loc")"
    if [ -n "$file" ] && [ -n "$line" ] && [ -f "$file" ]; then
      printf '%s:%s: %s; ' "${file#"$repo"/}" "$line" "$(sed -n "${line}p" "$file" | sed 's/^ *//; s/;\( *\/\/.*\)\{0,1\}$/\1/' | tr -s ' ')"
      any=1
    fi
  done < <(grep -E "Assert failed|Unreached cover" "$1" | head -3)
  if [ "$any" = 0 ]; then
    grep -E "failed!|ERROR|Error|rror:" "$1" | head -3 | sed 's/^## *[0-9:]* *//' | tr '\n' ' '
  fi
}

status=0
for unit in "${units[@]}"; do
  if [ -z "${plan[$unit]:-}" ]; then
    echo "$unit FAILED (no proof for it: the units are ${order[*]})"
    status=1
    continue
  fi
  read -r k base cov deep_cov files <<<"${plan[$unit]}"
  [ -n "$depth" ] && base="$depth"
  props_defs=""
  if [ "$deep" = 1 ]; then cov="$deep_cov"; props_defs="-DFORMAL_DEEP_COVER"; fi
  dir="$out/$unit"
  rm -rf "$dir"
  mkdir -p "$dir"
  t0="$(now)"

  reads=""
  for f in $files; do reads="$reads read_verilog -formal -DFORMAL $rtl/$f;"; done
  cutting=""
  if [ -n "${cut[$unit]:-}" ]; then
    m="\\\$paramod*${cut[$unit]}"
    cutting="opt_dff; opt_clean; select -assert-count 1 $m/w:f_valid;
      select -set ctrl $m/w:f_valid $m/w:f_tag %ci*;
      select -set keep @ctrl $m/t:\\\$adff $m/t:\\\$adffe %u %u;
      cutpoint $m/c:* @keep %d;"
  fi
  script="$reads read_verilog -formal -sv -I$repo/rtl/formal $props_defs $repo/rtl/formal/${unit}_props.sv;
    ${params:+chparam$params ${unit}_props;}
    hierarchy -check -top ${unit}_props; proc; chformal -early; $cutting
    flatten; opt_clean; check -assert; opt -full; memory; opt -full;
    async2sync; dffunmap; techmap; opt -fast; abc -g AND; dffunmap; opt_clean;
    write_smt2 -wires $dir/model.smt2"
  if ! yosys -q -l "$dir/yosys.log" -p "$script" >/dev/null 2>&1; then
    echo "$unit FAILED (yosys: see $dir/yosys.log): $(why "$dir/yosys.log")"
    status=1
    continue
  fi

  pids=()
  want() { [ -z "$only" ] || [[ ",$only," == *",$1,"* ]]; }
  want base && check base -t "$base" --dump-vcd "$dir/base.vcd"
  want induction && check induction -i -t "$k" --dump-vcd "$dir/induction.vcd"
  want cover && check cover -c -t "$cov"
  failed=()
  for name in base induction cover; do
    [ -n "${pids[$name]:-}" ] || continue
    rc=0
    wait "${pids[$name]}" || rc=$?
    ok="Status: PASSED"
    [ "$name" = induction ] && ok="Temporal induction successful"
    if [ "$rc" != 0 ] || ! grep -q "$ok" "$dir/$name.log"; then failed+=("$name"); fi
  done
  t="$(secs "$t0" "$(now)")"

  if [ "${#failed[@]}" = 0 ]; then
    done_=()
    want induction && done_+=("k-induction k=$k")
    want base && done_+=("base case $base steps")
    want cover && done_+=("covers reached within $cov")
    echo "$unit PASSED $(IFS=,; echo "${done_[*]}" | sed 's/,/, /g') (${t}s)"
  else
    status=1
    for name in "${failed[@]}"; do
      case "$name" in
        base) echo "$unit FAILED base case ($base steps): $(why "$dir/base.log")counterexample $dir/base.vcd" ;;
        induction) echo "$unit FAILED induction (k=$k): $(why "$dir/induction.log")counterexample $dir/induction.vcd" ;;
        cover) echo "$unit FAILED cover ($cov steps): $(why "$dir/cover.log")(see $dir/cover.log)" ;;
      esac
    done
  fi
done
exit "$status"
