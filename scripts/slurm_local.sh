#!/usr/bin/env bash
# A single-node Slurm on this machine, for the cluster test and the scaling
# measurements of docs/rollout.md: munged, slurmctld and slurmd of the Debian
# packages (scripts/bootstrap.sh installs them), configured, started and
# stopped by this script alone, everything under one folder.
#
#   scripts/slurm_local.sh start DIR    # a fresh cluster: config, key, daemons; waits until the node is idle
#   scripts/slurm_local.sh stop DIR     # cancels its jobs, ends the daemons it started (their pid files)
#   scripts/slurm_local.sh status DIR   # which daemons run, the node's state, the queue
#   scripts/slurm_local.sh env DIR      # prints the export line for sbatch, squeue, scontrol
#
# DIR holds slurm.conf, munge.key, the munge socket, pid files, state, spool
# and logs (log/munged.log, log/slurmctld.log, log/slurmd.log). Nothing under
# /etc/slurm or /etc/munge is read: the clients and daemons find slurm.conf
# through SLURM_CONF, munged gets its paths as options and slurm.conf points
# AuthInfo at its socket. The ports are derived from DIR (checked free at
# start), so clusters of different folders run side by side. Jobs run as the
# user who started it (root in a VM without systemd: no cgroups, processes
# tracked through /proc).
set -euo pipefail

usage() {
  echo "usage: scripts/slurm_local.sh start|stop|status|env DIR" >&2
  exit 1
}
[ $# -eq 2 ] || usage
action=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
conf=$dir/slurm.conf
run=$dir/run
log=$dir/log
socket=$run/munge.socket
export SLURM_CONF=$conf

for tool in munged slurmctld slurmd scontrol sinfo squeue scancel; do
  if ! command -v "$tool" >/dev/null 2>&1 && [ ! -x "/usr/sbin/$tool" ]; then
    echo "slurm_local.sh: $tool is not installed (scripts/bootstrap.sh installs munge, slurmctld, slurmd and slurm-client)" >&2
    exit 1
  fi
done
PATH=$PATH:/usr/sbin

# The pid in pid file $1 if that process is alive, is program $2 and belongs
# to this folder's cluster (DIR in its command line, munged's socket, or in
# its environment, the daemons' SLURM_CONF).
alive() {
  local pid
  pid=$(cat "$1" 2>/dev/null) || return 1
  [[ $pid =~ ^[0-9]+$ ]] || return 1
  [ -r "/proc/$pid/cmdline" ] || return 1
  tr '\0' ' ' <"/proc/$pid/cmdline" | grep -q -- "$2" || return 1
  cat "/proc/$pid/cmdline" "/proc/$pid/environ" 2>/dev/null | tr '\0' '\n' | grep -q -F -- "$dir/" || return 1
  echo "$pid"
}

# Ends the daemon of pid file $1 (program $2): TERM, then KILL after 10 s.
end_daemon() {
  local pid i
  pid=$(alive "$1" "$2") || { rm -f "$1"; return 0; }
  kill -TERM "$pid" 2>/dev/null || true
  for i in $(seq 100); do
    [ -d "/proc/$pid" ] || break
    sleep 0.1
  done
  if [ -d "/proc/$pid" ]; then
    echo "slurm_local.sh: $2 (pid $pid) did not end on SIGTERM within 10 s: SIGKILL" >&2
    kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -f "$1"
}

print_logs() {
  local f
  for f in "$log"/munged.log "$log"/slurmctld.log "$log"/slurmd.log; do
    [ -f "$f" ] || continue
    echo "---- $f (last 40 lines) ----" >&2
    tail -n 40 "$f" >&2
  done
}

# A free TCP port pair from a number derived from DIR: ctld, ctld + 1 (slurmd).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
pick_ports() {
  local h p i
  h=$(printf '%s' "$dir" | cksum | cut -d' ' -f1)
  p=$((20000 + (h % 10000) * 2))
  for i in $(seq 50); do
    if port_free "$p" && port_free $((p + 1)); then
      echo "$p"
      return 0
    fi
    p=$((p + 2))
    [ "$p" -lt 40000 ] || p=20000
  done
  echo "slurm_local.sh: no free port pair found near $((20000 + (h % 10000) * 2))" >&2
  return 1
}

write_conf() {
  local port=$1 node cpus mem hw
  node=$(hostname -s)
  hw=$(slurmd -C | head -n 1)
  cpus=$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$hw")
  mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$hw")
  [ -n "$cpus" ] && [ -n "$mem" ] || { echo "slurm_local.sh: cannot read CPUs and memory from 'slurmd -C': $hw" >&2; return 1; }
  # The node's line as slurmd -C gives it (sockets, cores, threads), on the loopback address.
  cat >"$conf" <<EOF
# Written by scripts/slurm_local.sh for $node; regenerated at each start.
ClusterName=twiplocal
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$(id -un)
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire: a requeued job waits this long before it starts again (120 s by default).
AuthInfo=socket=$socket,cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$run/slurmctld.pid
SlurmdPidFile=$run/slurmd.pid
SlurmctldLogFile=$log/slurmctld.log
SlurmdLogFile=$log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No systemd and no cgroups in a VM or container: processes found through /proc.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2
# Finished jobs stay in squeue -t all for 5 minutes (there is no accounting database).
MinJobAge=300
KillWait=5
InactiveLimit=0
Waittime=0
$(echo "$hw" | sed 's/ UpTime=.*//') NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
}

start() {
  if alive "$run/slurmctld.pid" slurmctld >/dev/null || alive "$run/slurmd.pid" slurmd >/dev/null ||
    alive "$run/munged.pid" munged >/dev/null; then
    echo "slurm_local.sh: a cluster of $dir is running already (scripts/slurm_local.sh stop $dir)" >&2
    exit 1
  fi
  if [ ${#socket} -gt 100 ]; then
    echo "slurm_local.sh: $socket is too long for a Unix socket (at most 100 characters): choose a shorter DIR" >&2
    exit 1
  fi
  rm -rf "$dir/state" "$dir/spool" "$run"
  mkdir -p "$dir/state" "$dir/spool" "$run" "$log"
  # munged wants its socket's folder and those above searchable by all, and
  # writable by no one else.
  chmod 0755 "$dir" "$run"
  chmod 0700 "$dir/state" "$dir/spool"
  : >"$log/munged.log"
  : >"$log/slurmctld.log"
  : >"$log/slurmd.log"
  local port
  port=$(pick_ports)
  write_conf "$port"
  if [ ! -s "$dir/munge.key" ]; then
    (umask 077 && head -c 1024 /dev/urandom >"$dir/munge.key")
  fi
  chmod 0400 "$dir/munge.key"

  local fail=0
  munged --socket="$socket" --key-file="$dir/munge.key" --pid-file="$run/munged.pid" \
    --log-file="$log/munged.log" --seed-file="$run/munged.seed" || fail=1
  if [ $fail = 0 ]; then slurmctld || fail=1; fi
  if [ $fail = 0 ]; then slurmd || fail=1; fi
  # Ready when the controller answers and the node is idle.
  local i state=""
  for i in $(seq 300); do
    [ $fail = 0 ] || break
    state=$(sinfo -h -n "$(hostname -s)" -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    if ! alive "$run/slurmctld.pid" slurmctld >/dev/null && [ "$i" -gt 20 ]; then fail=1; fi
    sleep 0.2
  done
  if [ $fail != 0 ] || [ "$state" != idle ]; then
    echo "slurm_local.sh: the cluster of $dir did not come up (node state '${state:-no answer}'); the daemons' logs:" >&2
    print_logs
    stop_all
    exit 1
  fi
  echo "slurm_local.sh: cluster up in $dir (controller port $port, node $(hostname -s) idle)" >&2
}

stop_all() {
  # The cluster's own jobs first, so no job step outlives its slurmd.
  if alive "$run/slurmctld.pid" slurmctld >/dev/null; then
    scancel --user="$(id -un)" 2>/dev/null || true
    local i
    for i in $(seq 100); do
      [ -z "$(squeue -h -t running,completing -o %A 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  end_daemon "$run/slurmd.pid" slurmd
  end_daemon "$run/slurmctld.pid" slurmctld
  end_daemon "$run/munged.pid" munged
}

status() {
  local d rc=0 pid
  for d in munged slurmctld slurmd; do
    if pid=$(alive "$run/$d.pid" "$d"); then echo "$d: running (pid $pid)"; else echo "$d: not running"; rc=3; fi
  done
  if [ $rc = 0 ]; then
    sinfo -N -o "%N %T %c %m"
    squeue -o "%i %j %T %M %R"
  fi
  return $rc
}

case $action in
  start) start ;;
  stop) stop_all ;;
  status) status ;;
  env) echo "export SLURM_CONF=$conf" ;;
  *) usage ;;
esac
