#!/usr/bin/env bash
# The merge after a sweep's array job (submitted with --dependency=afterok:<array job>).
#SBATCH --job-name=tmu-merge
set -euo pipefail
: "${TMU:?set TMU to the tmu binary}" "${OUT:?set OUT to the results folder}"
"$TMU" merge "$OUT"/shard_*.json --csv "$OUT/sweep.csv" --json "$OUT/sweep.json"
