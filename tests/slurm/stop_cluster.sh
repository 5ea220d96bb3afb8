#!/bin/bash
# Stops the test cluster that tests/slurm/start_cluster.sh DIR started: cancels its jobs, then
# ends slurmd, slurmctld and munged by the process ids in DIR/run/ (nothing else is signalled).
#
#   tests/slurm/stop_cluster.sh DIR [--remove]    (--remove also deletes DIR)
set -u

dir=${1:?usage: stop_cluster.sh DIR [--remove]}
[ -d "$dir" ] || exit 0
dir=$(cd "$dir" && pwd)

# Cancel what is still queued or running on this cluster (its own controller only).
if [ -f "$dir/slurm.conf" ] && [ -f "$dir/run/slurmctld.pid" ] && command -v scancel >/dev/null 2>&1; then
  export SLURM_CONF="$dir/slurm.conf"
  jobs=$(timeout 10 squeue -h -o %A 2>/dev/null | sort -u)
  if [ -n "$jobs" ]; then
    # shellcheck disable=SC2086
    timeout 10 scancel $jobs 2>/dev/null
    for _ in $(seq 1 20); do
      [ -z "$(timeout 10 squeue -h -o %A 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
fi

# Ends the process whose id is in file $1 if it is still running and is the program $2 (a stale
# pid file does not end another process that reused the id): TERM, then KILL after 10 s.
stop_pid_file() {
  local file=$1 name=$2 pid
  [ -f "$file" ] || return 0
  pid=$(cat "$file" 2>/dev/null)
  case "$pid" in '' | *[!0-9]*) rm -f "$file"; return 0 ;; esac
  if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 1 40); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.25
    done
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
  fi
  rm -f "$file"
}

stop_pid_file "$dir/run/slurmd.pid" slurmd
stop_pid_file "$dir/run/slurmctld.pid" slurmctld
stop_pid_file "$dir/run/munged.pid" munged

if [ "${2:-}" = "--remove" ]; then
  rm -rf "$dir"
fi
exit 0
