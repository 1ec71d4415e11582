#!/usr/bin/env bash
# .ci/slurm/stop.sh - stop the daemons started by .ci/slurm/start.sh (by pid file), root only.
# Adapted from the recipe in /work/shared/slurm/stop_slurm.sh. Idempotent: a daemon that is not
# running is skipped. Cancels queued/running jobs first so no job outlives slurmd.
#   --purge   also delete all state (job state, spool, accounting DB, logs) for a clean next start
set -uo pipefail
BASE=${SLURM_CI_BASE:-/var/spool/slurm-ci}
RUN=/run/slurm-ci
[ "$(id -u)" = 0 ] || { echo "[.ci/slurm] ERROR: must run as root" >&2; exit 1; }

stop_pidfile() {  # stop_pidfile PIDFILE NAME
  local f=$1 name=$2 pid i
  [ -s "$f" ] || return 0
  pid=$(cat "$f")
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    echo "[.ci/slurm] stopping $name (pid $pid)"
    kill "$pid" 2>/dev/null
    for i in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -0 "$pid" 2>/dev/null && { echo "[.ci/slurm] $name did not exit, SIGKILL"; kill -9 "$pid"; }
  fi
  rm -f "$f"
}

# cancel jobs still queued/running so no slurmstepd/job processes outlive slurmd
if [ -s "$RUN/slurmctld.pid" ] && kill -0 "$(cat "$RUN/slurmctld.pid")" 2>/dev/null; then
  jobs=$(squeue -h -o %A 2>/dev/null | sort -u)
  if [ -n "$jobs" ]; then
    echo "[.ci/slurm] cancelling jobs: $(echo $jobs)"
    scancel $jobs 2>/dev/null
    for i in $(seq 1 50); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  fi
fi

stop_pidfile "$RUN/slurmd.pid"    slurmd
stop_pidfile "$RUN/slurmctld.pid" slurmctld
stop_pidfile "$RUN/slurmdbd.pid"  slurmdbd
stop_pidfile "$RUN/mariadbd.pid"  mariadbd
stop_pidfile /run/munge/munged.pid munged

if [ "${1:-}" = "--purge" ]; then
  echo "[.ci/slurm] removing state in $BASE"
  rm -rf "$BASE"
fi
exit 0
