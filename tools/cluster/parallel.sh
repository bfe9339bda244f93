#!/usr/bin/env bash
# A sharded sweep on one box with GNU parallel: N shards, as many at a time as there are cores
# (each shard also spreads its cells over the cores: -j sets how many shards share them), then
# the merge. The line itself, for a shell:
#   parallel -j "$(nproc)" "$TMU" sweep "$SET" [options] --shard {}/N --out "$OUT"/shard_{}.json ::: $(seq 0 $((N-1))) \
#     && "$TMU" merge "$OUT"/shard_*.json --csv "$OUT"/sweep.csv --json "$OUT"/sweep.json
#   tools/cluster/parallel.sh N TMU SET OUT [sweep options...]
set -euo pipefail
n="${1:?usage: parallel.sh N TMU SET OUT [sweep options...]}"
tmu="${2:?TMU}" set="${3:?SET}" out="${4:?OUT}"
shift 4
command -v parallel >/dev/null || { echo "parallel.sh: GNU parallel missing: apt-get install -y parallel" >&2; exit 1; }
mkdir -p "$out"
rm -f "$out"/shard_*.json
parallel --will-cite --halt now,fail=1 -j "$(nproc)" "$tmu" sweep "$set" "$@" --shard '{}/'"$n" --out "$out/shard_{}.json" ::: $(seq 0 $((n - 1)))
"$tmu" merge "$out"/shard_*.json --csv "$out/sweep.csv" --json "$out/sweep.json"
