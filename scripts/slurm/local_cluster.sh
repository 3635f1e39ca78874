#!/bin/sh
# A single-node Slurm cluster on this machine (Debian's slurm-wlm and munge; root, no systemd),
# for trying scripts/slurm/batch_array.sh and for the CTest test (docs/batch.md, "Slurm").
#   scripts/slurm/local_cluster.sh start STATE_DIR   # munged, slurmctld, slurmd; waits for the node
#   scripts/slurm/local_cluster.sh stop STATE_DIR    # stops the three by the pids they recorded
# STATE_DIR holds the logs and pid files. start exits 0 when the node is idle, 77 when Slurm cannot
# start here (not installed, not root, or the daemons did not come up), after stopping what it
# started. Writes /etc/slurm/slurm.conf (the existing one is kept as slurm.conf.graspsim-saved).
set -u
cmd=${1:-}; state=${2:-}
if [ -z "$cmd" ] || [ -z "$state" ]; then
  echo "usage: $0 start|stop STATE_DIR" >&2
  exit 2
fi
mkdir -p "$state"
state=$(realpath "$state")

stop_pidfile() {
  if [ -f "$1" ]; then
    pid=$(cat "$1" 2>/dev/null || true)
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
      kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null
    fi
    rm -f "$1"
  fi
}

stop() {
  stop_pidfile "$state/slurmd.pid"
  stop_pidfile "$state/slurmctld.pid"
  stop_pidfile "$state/munged.pid"
}

if [ "$cmd" = stop ]; then
  stop
  exit 0
fi
[ "$cmd" = start ] || { echo "$0: unknown command '$cmd'" >&2; exit 2; }

cannot() {
  echo "$0: Slurm cannot start here: $1" >&2
  stop
  exit 77
}
for b in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$b" >/dev/null 2>&1 || [ -x "/usr/sbin/$b" ] || cannot "$b not installed (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" -eq 0 ] || cannot "not root"
PATH=$PATH:/usr/sbin
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)

# munge
[ -f /etc/munge/munge.key ] || cannot "no /etc/munge/munge.key"
mkdir -p /run/munge && chown munge:munge /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  su -s /bin/sh munge -c "/usr/sbin/munged --pid-file=/run/munge/munged.pid" >"$state/munged.log" 2>&1 ||
    cannot "munged did not start ($(tail -1 "$state/munged.log"))"
  cp /run/munge/munged.pid "$state/munged.pid" 2>/dev/null || true
  sleep 0.5
  munge -n | unmunge >/dev/null 2>&1 || cannot "munge does not work"
fi

# slurm.conf
mkdir -p /etc/slurm /var/spool/slurmd /var/spool/slurmctld
chown slurm:slurm /var/spool/slurmctld 2>/dev/null || true
if [ -f /etc/slurm/slurm.conf ] && ! grep -q '^# graspsim local cluster' /etc/slurm/slurm.conf; then
  cp /etc/slurm/slurm.conf /etc/slurm/slurm.conf.graspsim-saved
fi
cat >/etc/slurm/slurm.conf <<CONF
# graspsim local cluster (scripts/slurm/local_cluster.sh)
ClusterName=local
SlurmctldHost=$host
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
SlurmctldTimeout=30
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
CONF
slurmctld -L "$state/slurmctld.log" || cannot "slurmctld did not start ($(tail -1 "$state/slurmctld.log" 2>/dev/null))"
slurmd -L "$state/slurmd.log" || cannot "slurmd did not start ($(tail -1 "$state/slurmd.log" 2>/dev/null))"
for _ in $(seq 1 60); do
  s=$(sinfo -h -N -o %T 2>/dev/null | head -1)
  case $s in idle* | mixed* | allocated*) echo "$0: node $host $s ($cpus CPUs)"; exit 0 ;; esac
  sleep 0.5
done
cannot "the node did not become idle within 30 s (state '${s:-none}'; $state/slurmctld.log)"
