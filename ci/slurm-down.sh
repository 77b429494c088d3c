#!/usr/bin/env bash
# Tear down the single-node SLURM of ci/slurm-up.sh: cancel every job left in its queue,
# then stop slurmd, slurmctld and munged by the pids in their pid files (never by name),
# waiting for each to exit (SIGTERM, then SIGKILL after 15 s).  Safe to run twice, or
# when slurm-up.sh failed half-way; always exits 0 unless a daemon would not die.
set -uo pipefail

STATE=${BPMPIPE_SLURM_STATE:-/var/tmp/bpmpipe-slurm}
say() { echo "slurm-down: $*"; }
status=0

if [[ -s $STATE/slurmctld.pid ]] && kill -0 "$(cat "$STATE"/slurmctld.pid)" 2>/dev/null; then
    left=$(squeue -h -o %i 2>/dev/null | tr '\n' ' ')
    if [[ -n ${left// } ]]; then
        say "cancelling leftover jobs: $left"
        # shellcheck disable=SC2086
        scancel $left 2>/dev/null || true
        for _ in $(seq 60); do
            [[ -z $(squeue -h -o %i 2>/dev/null) ]] && break
            sleep 0.5
        done
        [[ -z $(squeue -h -o %i 2>/dev/null) ]] || say "jobs still listed: $(squeue -h 2>/dev/null)"
    fi
fi

stop() {  # stop <name> <pidfile>
    local name=$1 pidfile=$2 pid
    [[ -s $pidfile ]] || return 0
    pid=$(cat "$pidfile")
    if ! kill -0 "$pid" 2>/dev/null; then
        rm -f "$pidfile"; return 0
    fi
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 150); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
        say "$name (pid $pid) ignored SIGTERM for 15 s: SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
        sleep 0.5
    fi
    if kill -0 "$pid" 2>/dev/null; then
        say "$name (pid $pid) still running"; status=1
    else
        say "stopped $name (pid $pid)"; rm -f "$pidfile"
    fi
}

stop slurmd "$STATE"/slurmd.pid
stop slurmctld "$STATE"/slurmctld.pid
stop munged "$STATE"/munged.pid
rm -f /run/munge/munged.pid
exit $status
