#!/usr/bin/env bash
# A sharded sweep on a Slurm cluster: N array tasks, then a merge job that runs only if all of
# them succeeded (--dependency=afterok). Prints the merge job's id.
#   tools/cluster/submit_slurm.sh N TMU SET OUT [sweep options...]
# e.g. tools/cluster/submit_slurm.sh 8 "$PWD/target/release/tmu" "$PWD/scenes/workloads/planar.json" \
#        "$PWD/results" --sizes 1,2,4,8,16,32,64 --ways 1,2,4,8
# Paths must be visible from the compute nodes (absolute, on a shared file system).
set -euo pipefail
n="${1:?usage: submit_slurm.sh N TMU SET OUT [sweep options...]}"
export TMU="${2:?TMU}" SET="${3:?SET}" OUT="${4:?OUT}"
shift 4
export SWEEP_ARGS="$*"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$OUT"
rm -f "$OUT"/shard_*.json
array="$(sbatch --parsable --export=ALL --array="0-$((n - 1))" --output="$OUT/sweep_%a.log" "$here/sweep_array.sbatch")"
array="${array%%;*}"
merge="$(sbatch --parsable --export=ALL --dependency="afterok:$array" --output="$OUT/merge.log" "$here/merge.sbatch")"
echo "${merge%%;*}"
