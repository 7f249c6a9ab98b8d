#!/usr/bin/env bash
# A one-node Slurm cluster on localhost (Debian's slurm-wlm and munge, no systemd), for testing
# job arrays. Everything it makes lives under STATE_DIR (default build/slurm-local): slurm.conf,
# the state and spool directories, the daemons' logs and PID files.
#
#   scripts/slurm_local.sh start [STATE_DIR]   # prints "export SLURM_CONF=..." on success
#   scripts/slurm_local.sh stop  [STATE_DIR]   # stops the daemons it started (by their PIDs)
#
# Needs root (slurmd runs jobs as their users; munged's key must belong to munge). Exit 0 when
# the node is idle, 77 when Slurm cannot run here (not root, packages missing), 1 on a failure.
set -euo pipefail
cmd=${1:-}
dir=$(realpath -m "${2:-build/slurm-local}")
conf="$dir/slurm.conf"

skip() { echo "slurm_local: cannot run Slurm here: $*" >&2; exit 77; }

pid_of() { [ -s "$1" ] && cat "$1" || true; }

# Stops a daemon by its PID file: SIGTERM, then SIGKILL after a grace period (slurmd may ignore
# SIGTERM while it registers with the controller).
stop_pid() {
  local file=$1 name=$2 pid
  pid=$(pid_of "$file")
  [ -n "$pid" ] || return 0
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "slurm_local: $name ($pid) ignored SIGTERM for 5 s: SIGKILL" >&2
      kill -KILL "$pid" 2>/dev/null || true
    fi
  fi
  rm -f "$file"
}

stop() {
  stop_pid "$dir/slurmd.pid" slurmd
  stop_pid "$dir/slurmctld.pid" slurmctld
  stop_pid "$dir/munged.pid" munged
}

start() {
  [ "$(id -u)" -eq 0 ] || skip "not root (slurmd and munged need it)"
  for b in munged slurmctld slurmd sinfo sbatch; do
    command -v "$b" >/dev/null || [ -x "/usr/sbin/$b" ] || skip "$b is not installed (scripts/deps.sh installs slurm-wlm and munge)"
  done
  export PATH="$PATH:/usr/sbin"
  mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
  # munge: the key readable by munge's user only, its socket and PID file in our directory.
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=128 status=none
  fi
  chown munge: /etc/munge/munge.key && chmod 0400 /etc/munge/munge.key
  chown munge: "$dir/munge"
  mkdir -p /run/munge /var/log/munge /var/lib/munge && chown munge: /run/munge /var/log/munge /var/lib/munge
  if ! kill -0 "$(pid_of "$dir/munged.pid")" 2>/dev/null; then
    runuser -u munge -- munged --force --pid-file="$dir/munge/munged.pid" --socket=/run/munge/munge.socket.2 \
      --log-file="$dir/munge/munged.log" || { stop; skip "munged does not start (see $dir/munge/munged.log)"; }
    for _ in $(seq 1 50); do [ -s "$dir/munge/munged.pid" ] && break; sleep 0.1; done
    cp "$dir/munge/munged.pid" "$dir/munged.pid"
  fi
  cat > "$conf" <<EOF
ClusterName=amfce-local
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
MpiDefault=none
KillWait=5
MinJobAge=300
EOF
  export SLURM_CONF="$conf"
  slurmctld -i -f "$conf" || { stop; echo "slurm_local: slurmctld failed (see $dir/slurmctld.log)" >&2; exit 1; }
  slurmd -N localhost -f "$conf" || { stop; echo "slurm_local: slurmd failed (see $dir/slurmd.log)" >&2; exit 1; }
  for _ in $(seq 1 100); do
    state=$(sinfo -h -N -o %T 2>/dev/null | head -1 || true)
    if [ "$state" = "idle" ]; then
      echo "export SLURM_CONF=$conf"
      return 0
    fi
    sleep 0.2
  done
  echo "slurm_local: the node did not become idle in 20 s (state '${state:-none}'; see $dir/slurmctld.log, $dir/slurmd.log)" >&2
  stop
  exit 1
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: $0 start|stop [STATE_DIR]" >&2; exit 2 ;;
esac
