#!/bin/bash
# Starts a single-node Slurm cluster on this host for the tests (issue 6): munged, slurmctld and
# slurmd from Debian's munge and slurm-wlm, with every key, configuration, socket, state, spool,
# pid and log file under DIR (nothing in /etc, /run or /var is used or changed). The daemons run
# as the calling user (root here: SlurmUser=root). Stop it with tests/slurm/stop_cluster.sh DIR.
#
#   tests/slurm/start_cluster.sh DIR     -> prints "SLURM_CONF=DIR/slurm.conf" when the node is idle
#
# Exit codes: 0 running; 77 Slurm or munge is not installed (a test skips); 1 it did not start
# (the daemons' log tails are printed; whatever started is stopped again).
set -u

dir=${1:?usage: start_cluster.sh DIR}
here=$(cd "$(dirname "$0")" && pwd)
PATH=$PATH:/usr/sbin:/sbin  # munged, slurmctld, slurmd

for tool in munged mungekey slurmctld slurmd sinfo sbatch squeue ss; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "start_cluster.sh: $tool not found: install slurm-wlm and munge (make deps)" >&2
    exit 77
  fi
done

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
if [ -f "$dir/run/slurmctld.pid" ] || [ -f "$dir/run/munged.pid" ]; then
  "$here/stop_cluster.sh" "$dir" >/dev/null 2>&1
fi
rm -rf "$dir/munge" "$dir/state" "$dir/spool" "$dir/run" "$dir/log" "$dir/slurm.conf"
mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/run" "$dir/log"
chmod 0700 "$dir/munge"

fail() {
  echo "start_cluster.sh: $1" >&2
  for f in "$dir/log/munged.log" "$dir/log/slurmctld.log" "$dir/log/slurmd.log"; do
    if [ -s "$f" ]; then
      echo "--- last lines of $f" >&2
      tail -n 8 "$f" >&2
    fi
  done
  "$here/stop_cluster.sh" "$dir" >/dev/null 2>&1
  exit 1
}

# munge: a fresh key, a private socket (unix socket paths are limited to 107 bytes).
socket="$dir/munge/munge.socket"
if [ ${#socket} -gt 100 ]; then
  echo "start_cluster.sh: $socket is too long for a unix socket; use a shorter DIR" >&2
  exit 1
fi
mungekey --create --keyfile="$dir/munge/munge.key" --bits=1024 >/dev/null 2>&1 ||
  fail "mungekey could not create $dir/munge/munge.key"
chmod 0600 "$dir/munge/munge.key"
munged --socket="$socket" --key-file="$dir/munge/munge.key" --pid-file="$dir/run/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munged.seed" --force ||
  fail "munged did not start"

# Two free TCP ports next to each other for slurmctld and slurmd (not Slurm's default 6817/6818,
# so a real installation on this host is not disturbed).
port=""
for p in $(seq 16817 2 16999); do
  if [ -z "$(ss -Htan "( sport = :$p or sport = :$((p + 1)) )" 2>/dev/null)" ]; then
    port=$p
    break
  fi
done
[ -n "$port" ] || fail "no free pair of TCP ports in 16817-17000"

host=$(hostname -s)
# The node as slurmd sees it (CPUs, sockets, cores, threads, RealMemory), so it is not drained
# for a configuration that does not match the hardware.
node=$(slurmd -C 2>/dev/null | head -n 1)
case "$node" in
  NodeName=*) ;;
  *) fail "slurmd -C did not describe this node: $node" ;;
esac
node=${node#NodeName=* }

user=$(id -un)
cat >"$dir/slurm.conf" <<EOF
# A single-node test cluster written by tests/slurm/start_cluster.sh; everything under $dir.
ClusterName=aquatoftest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MailProg=/bin/true
KillWait=5
MinJobAge=60
InactiveLimit=0
NodeName=$host NodeAddr=127.0.0.1 $node State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" -N "$host" || fail "slurmd did not start"

# Wait (up to 60 s) until the node is idle.
for _ in $(seq 1 120); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null | head -n 1)
  if [ "$state" = "idle" ]; then
    echo "SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 0.5
done
fail "the node did not become idle in 60 s (sinfo: ${state:-no answer})"
