#!/usr/bin/env bash
# Lint every rtl/*.v with Verilator -Wall, each file with its own --top-module (the
# module is named after the file). A unit may consist of several files: the modules a
# file instantiates are looked up by name in rtl/ (`-y rtl`: module <m> is rtl/<m>.v),
# so each top is linted together with every file it needs. Files that are only parts of
# a unit (e.g. the generated ROMs of tex_addr_gen) are rtl/*.v files too and are linted
# on their own as well. Exits non-zero on any warning or error.
#
# usage: tools/lint.sh [module ...]     (default: every rtl/*.v; runs from any directory)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

if [ "$#" -gt 0 ]; then
  files=()
  for m in "$@"; do files+=("rtl/$m.v"); done
else
  shopt -s nullglob
  files=(rtl/*.v)
  shopt -u nullglob
fi
if [ "${#files[@]}" -eq 0 ]; then
  echo "lint: no rtl/*.v files" >&2
  exit 1
fi

status=0
for f in "${files[@]}"; do
  top="$(basename "$f" .v)"
  if out="$(verilator --lint-only -Wall -y rtl --top-module "$top" "$f" 2>&1)" && [ -z "$out" ]; then
    echo "$top lint clean"
  else
    echo "$top lint FAILED"
    printf '%s\n' "$out"
    status=1
  fi
done
exit "$status"
