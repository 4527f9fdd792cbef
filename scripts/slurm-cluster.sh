#!/usr/bin/env bash
# A throwaway single-node Slurm cluster for the tests of the Slurm executor:
# munged, slurmctld and slurmd as plain background processes (no systemd, no
# cgroups, no accounting database), all state under one directory.
#
#   scripts/slurm-cluster.sh start DIR [CPUS]   # DIR: empty or absent; prints SLURM_CONF=...
#   scripts/slurm-cluster.sh stop DIR           # cancels every job, stops the daemons
#   scripts/slurm-cluster.sh available          # exit 0 when the Debian packages are installed
#
# Clients (sbatch, squeue, scancel, and `spp serve --executor slurm`) find the
# cluster through SLURM_CONF=DIR/slurm.conf; sbatch passes it on to the jobs.
# The node has CPUS slots (default: the machine's cores; more than the
# hardware is allowed), one per one-CPU task. Daemon logs: DIR/log/.
set -euo pipefail

tools=(munged mungekey munge slurmctld slurmd sbatch squeue scancel sinfo scontrol ss)

available() {
  local t
  for t in "${tools[@]}"; do
    command -v "$t" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "$t" >/dev/null 2>&1 || {
      echo "slurm-cluster: $t not found (scripts/setup.sh installs slurmctld slurmd slurm-client munge)" >&2
      return 1
    }
  done
}

# poll SECONDS PID CMD...: runs CMD every 0.1 s until it succeeds; gives up
# after SECONDS, or at once when the daemon PID has died (its log is shown).
poll() {
  local tries=$(($1 * 10)) pid=$2
  shift 2
  until "$@" >/dev/null 2>&1; do
    if ((tries-- <= 0)) || ! kill -0 "$pid" 2>/dev/null; then
      echo "slurm-cluster: gave up waiting for: $*" >&2
      tail -n 5 "$dir"/log/*.out >&2 || true
      return 1
    fi
    sleep 0.1
  done
}

node_idle() { [ "$(sinfo -h -n "$node" -o %T)" = idle ]; }
no_jobs() { [ -z "$(squeue -h -o %i)" ]; }
gone() { ! kill -0 "$1" 2>/dev/null; }

# Two free TCP ports p and p+1 for slurmctld and slurmd.
free_ports() {
  local p
  while :; do
    p=$((20000 + RANDOM % 20000))
    ss -Hltn "( sport = :$p or sport = :$((p + 1)) )" | grep -q . || break
  done
  echo "$p"
}

write_conf() {
  local port=$1 cpus=$2 user
  user=$(id -un)
  # Loopback-only listening needs the host name to resolve to loopback.
  local comm="#"
  getent hosts "$(hostname)" | grep -q '^127\.' && comm="CommunicationParameters=NoInAddrAny,NoCtldInAddrAny"
  cat >"$dir/slurm.conf" <<EOF
ClusterName=spp-test
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge.sock
$comm
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
# No cgroups: processes of a job are tracked through /proc.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
# One slot per CPU; CPUs may exceed the hardware (config_overrides).
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
# scancel: SIGTERM, then SIGKILL 5 s later.
KillWait=5
MinJobAge=300
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  local cpus=$1 port
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd)
  [ -z "$(ls -A "$dir")" ] || { echo "slurm-cluster: $dir is not empty" >&2; exit 1; }
  # munged wants every directory above its socket searchable by all (a
  # mktemp -d parent is 0700): ours are opened up, anyone else's is an error.
  chmod 755 "$dir"
  local p=$dir
  while p=$(dirname "$p"); [ "$p" != / ]; do
    case $(stat -c %A "$p") in
      *x | *t) ;;
      *) if [ -O "$p" ]; then chmod a+x "$p"; else
        echo "slurm-cluster: munged needs $p searchable by all" >&2; exit 1; fi ;;
    esac
  done
  mkdir -p "$dir"/{state,spool,log}
  export SLURM_CONF=$dir/slurm.conf
  port=$(free_ports)
  write_conf "$port" "$cpus"
  mungekey --create --keyfile="$dir/munge.key" 2>/dev/null || head -c 1024 /dev/urandom >"$dir/munge.key"
  chmod 400 "$dir/munge.key"
  # Daemons in the foreground of a background job, every descriptor
  # redirected, so the caller's pipes close when this script exits.
  munged -F --key-file="$dir/munge.key" --socket="$dir/munge.sock" --pid-file="$dir/munged.pid" \
    --seed-file="$dir/munged.seed" </dev/null >/dev/null 2>"$dir/log/munged.out" &
  echo $! >"$dir/pid.munged"
  poll 10 "$(cat "$dir/pid.munged")" munge -n -S "$dir/munge.sock"
  slurmctld -D -c -f "$SLURM_CONF" </dev/null >"$dir/log/slurmctld.out" 2>&1 &
  echo $! >"$dir/pid.slurmctld"
  poll 20 "$(cat "$dir/pid.slurmctld")" scontrol ping
  slurmd -D -f "$SLURM_CONF" </dev/null >"$dir/log/slurmd.out" 2>&1 &
  echo $! >"$dir/pid.slurmd"
  poll 30 "$(cat "$dir/pid.slurmd")" node_idle
  echo "SLURM_CONF=$SLURM_CONF"
}

stop() {
  set +e
  [ -f "$dir/slurm.conf" ] || return 0
  export SLURM_CONF=$dir/slurm.conf
  local pid name
  # Jobs first: a running job outlives its slurmd.
  if [ -f "$dir/pid.slurmctld" ] && kill -0 "$(cat "$dir/pid.slurmctld")" 2>/dev/null; then
    scancel --user="$(id -un)" 2>/dev/null
    poll 20 "$(cat "$dir/pid.slurmctld")" no_jobs
  fi
  # The Slurm daemons take about 2 s each to exit: stop them together, then munged.
  local names
  for names in "slurmd slurmctld" munged; do
    for name in $names; do
      [ -f "$dir/pid.$name" ] && kill "$(cat "$dir/pid.$name")" 2>/dev/null
    done
    for name in $names; do
      [ -f "$dir/pid.$name" ] || continue
      pid=$(cat "$dir/pid.$name")
      poll 10 "$$" gone "$pid" || kill -9 "$pid" 2>/dev/null
      rm -f "$dir/pid.$name"
    done
  done
  return 0
}

PATH=$PATH:/usr/sbin
node=$(hostname -s)
case "${1:-}" in
  available) available ;;
  start) [ $# -ge 2 ] || { echo "usage: $0 start DIR [CPUS]" >&2; exit 2; }; dir=$2; available; start "${3:-$(nproc)}" ;;
  stop) [ $# -ge 2 ] || { echo "usage: $0 stop DIR" >&2; exit 2; }; dir=$2; stop ;;
  *) echo "usage: $0 start DIR [CPUS] | stop DIR | available" >&2; exit 2 ;;
esac
