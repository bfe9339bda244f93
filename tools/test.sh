#!/usr/bin/env bash
# The whole test suite, on a fresh machine: installs the HDL tools and z3 when they are missing
# (as root, from Debian's packages), then formatting, clippy, RTL lint and every test,
# co-simulation, testbenches under Icarus and Verilator, synthesis, formal proofs and
# mutation included.
# Nothing is skipped: a tool that cannot be had fails the run and says which.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

missing=()
# slurmctld, slurmd, sbatch and munged: the single-node Slurm that the cluster-sweep test starts
# (crates/tex_cli/tests/cluster.rs); parallel: GNU parallel, for the one-box sharded sweep.
for tool in verilator iverilog yosys z3 g++ slurmctld slurmd sbatch munged parallel; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
if [ "${#missing[@]}" -gt 0 ]; then
  pkgs=()
  for t in "${missing[@]}"; do
    case "$t" in
      slurmctld | slurmd | sbatch) pkgs+=(slurm-wlm) ;;
      munged) pkgs+=(munge) ;;
      *) pkgs+=("$t") ;;
    esac
  done
  mapfile -t pkgs < <(printf '%s\n' "${pkgs[@]}" | sort -u)
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "test.sh: installing ${pkgs[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${pkgs[@]}" >/dev/null
  else
    echo "test.sh: missing ${missing[*]}: install them (Debian: apt-get install -y ${pkgs[*]}) or run as root" >&2
    exit 1
  fi
fi
echo "test.sh: $(verilator --version | head -1); $(iverilog -V 2>&1 | head -1); $(yosys -V); $(z3 --version); $(slurmctld -V); $(parallel --version | head -1)"

# pycachesim 0.3.1, the independent cache simulator crates/tex_cli/tests/pycachesim.rs checks
# our miss counts against, in the git-ignored venv data/pycachesim (a no-op once there).
bash tools/fetch_pycachesim.sh || { echo "test.sh: pycachesim could not be installed (see the line above)" >&2; exit 1; }

# Disk: a clean run's target directory peaks at 2.6 GiB (line tables only, no incremental
# caches; with full debug info and incremental builds a fresh clone took 7.1 to 7.5 GiB after
# the suite, and a CI run ran out of disk). Incremental caches only help a rebuild after an
# edit, so the suite builds without them. A disk too small fails now, with the figures, not
# in a linker an hour in.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
target_dir="${CARGO_TARGET_DIR:-target}"
mkdir -p "$target_dir"
need_gib=4
need_kib=$((need_gib * 1024 * 1024))
used_kib=$(du -sk "$target_dir" | awk '{print $1}')
free_kib=$(df -Pk "$target_dir" | awk 'NR == 2 {print $4}')
if [ $((free_kib + used_kib)) -lt "$need_kib" ]; then
  echo "test.sh: $target_dir: $((free_kib / 1048576)) GiB free and $((used_kib / 1048576)) GiB already built; a clean run needs about $need_gib GiB: free some disk" >&2
  exit 1
fi

cargo fmt --all -- --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
bash tools/lint.sh
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
set +e
cargo test --workspace --no-fail-fast 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
set -e
# One closing line for the whole suite, summed over every test binary.
awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
     END { printf "TOTAL: %d passed, %d failed\n", p, f }' "$log"
exit "$status"
