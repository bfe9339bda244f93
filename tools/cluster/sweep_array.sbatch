#!/usr/bin/env bash
# One shard of a sweep per array task: submitted by tools/cluster/submit_slurm.sh, or by hand:
#   TMU=target/release/tmu SET=scenes/workloads/planar.json OUT=results SWEEP_ARGS="--sizes 4,8,16" \
#     sbatch --export=ALL --array=0-7 tools/cluster/sweep_array.sbatch
#SBATCH --job-name=tmu-sweep
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${TMU:?set TMU to the tmu binary}" "${SET:?set SET to a scene or workload set}" "${OUT:?set OUT to the results folder}"
i="${SLURM_ARRAY_TASK_ID:?not an array task}"
n="${SLURM_ARRAY_TASK_COUNT:?not an array task}"
# SWEEP_ARGS is split into words on purpose: it holds the sweep's options.
# shellcheck disable=SC2086
"$TMU" sweep "$SET" ${SWEEP_ARGS:-} --shard "$i/$n" --out "$OUT/shard_$i.json"
