#!/usr/bin/env bash
# A single-node Slurm on this machine, for the cluster-sweep tests (../shared/SLURM.md's recipe):
#   tools/cluster/local_slurm.sh start DIR   # munge (if not running), slurmctld and slurmd, state in DIR
#   tools/cluster/local_slurm.sh stop DIR    # stops the daemons it started, by their pid files
# After start, `export SLURM_CONF=DIR/slurm.conf` and sbatch/squeue/scontrol work. Needs root and
# Debian's slurm-wlm and munge (tools/test.sh installs them). Every wait is bounded.
set -euo pipefail
cmd="${1:?usage: local_slurm.sh start|stop DIR}"
dir="$(mkdir -p "${2:?usage: local_slurm.sh start|stop DIR}" && cd "$2" && pwd)"
conf="$dir/slurm.conf"

stop() {
  for d in slurmd slurmctld; do
    if [ -f "$dir/$d.pid" ]; then
      pid="$(cat "$dir/$d.pid")"
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$d.pid"
    fi
  done
  if [ -f "$dir/munged.started" ]; then
    pid="$(cat /run/munge/munged.pid 2>/dev/null || true)"
    [ -n "$pid" ] && kill "$pid" 2>/dev/null || true
    rm -f "$dir/munged.started"
  fi
}

case "$cmd" in
  stop) stop; exit 0 ;;
  start) ;;
  *) echo "local_slurm.sh: unknown command $cmd (start or stop)" >&2; exit 2 ;;
esac

[ "$(id -u)" -eq 0 ] || { echo "local_slurm.sh: a local Slurm needs root (slurmd runs jobs as root)" >&2; exit 1; }
for t in slurmctld slurmd sbatch munged munge; do
  command -v "$t" >/dev/null || { echo "local_slurm.sh: $t missing: apt-get install -y slurm-wlm munge" >&2; exit 1; }
done

# munge: a key, its folders, the daemon (left running if it already was).
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  install -d -o munge -g munge -m 700 /etc/munge /var/log/munge /var/lib/munge
  install -d -o munge -g munge -m 755 /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    head -c 1024 /dev/urandom > /etc/munge/munge.key
  fi
  chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
  runuser -u munge -- munged --force
  touch "$dir/munged.started"
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n | unmunge >/dev/null || { echo "local_slurm.sh: munged does not answer" >&2; exit 1; }
fi

host="$(hostname -s)"
mkdir -p "$dir/state" "$dir/spool"
cat > "$conf" <<CONF
ClusterName=tmu
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=6917
SlurmdPort=6918
MpiDefault=none
NodeName=$host CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"
trap 'stop' ERR
slurmctld -f "$conf"
slurmd -f "$conf"
for _ in $(seq 150); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
  sleep 0.2
done
state="$(sinfo -h -o %T 2>/dev/null || true)"
case "$state" in
  idle*|mixed*|allocated*) echo "local_slurm.sh: node $host $state (SLURM_CONF=$conf)" ;;
  *) echo "local_slurm.sh: the node did not come up (state '$state'); see $dir/slurmctld.log and $dir/slurmd.log" >&2; stop; exit 1 ;;
esac
