#!/usr/bin/env bash
# Bring up a single-node SLURM on this machine, as root, without systemd (CI and local
# tests of the `slurm` profile; docs/slurm.md).  About 10 s on a fresh Debian 12 machine,
# apt included.  Tear it down with ci/slurm-down.sh (by the pids written here).
#
#   bash ci/slurm-up.sh          # packages, munge key, slurm.conf, daemons, wait for idle
#
# What it does:
#   * installs slurmctld, slurmd, slurm-client and munge (Debian packages) if missing;
#   * creates a munge key if there is none and starts munged as the munge user;
#   * writes /etc/slurm/slurm.conf: one node (this host, NodeAddr 127.0.0.1) with the
#     machine's real CPU count (nproc) and RealMemory a little below MemTotal (else the
#     node drains with "Low RealMemory"), one default partition `debug`, no accounting,
#     MpiDefault=pmi2, ProctrackType=proctrack/linuxproc, TaskPlugin=task/none;
#   * starts slurmctld and slurmd in the background (they daemonize), their pid files
#     and logs under $BPMPIPE_SLURM_STATE (default /var/tmp/bpmpipe-slurm);
#   * waits until the node is idle (at most 60 s), else prints the logs and fails.
# Refuses if slurm.conf exists and was not written by this script, or if daemons it
# started are still running (run ci/slurm-down.sh first).
set -euo pipefail

STATE=${BPMPIPE_SLURM_STATE:-/var/tmp/bpmpipe-slurm}
CONF=/etc/slurm/slurm.conf
MARK="# written by bpmpipe ci/slurm-up.sh"
NODE=$(hostname -s)
started=$(date +%s%N)

say() { echo "slurm-up: $*"; }
alive() { [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

if [[ $(id -u) -ne 0 ]]; then
    say "must run as root"; exit 1
fi
for pidfile in "$STATE"/munged.pid "$STATE"/slurmctld.pid "$STATE"/slurmd.pid; do
    if alive "$pidfile"; then
        say "$(basename "$pidfile" .pid) (pid $(cat "$pidfile")) is still running: run ci/slurm-down.sh first"
        exit 1
    fi
done

# ---- packages
need=()
[[ -x /usr/sbin/slurmctld ]] || need+=(slurmctld)
[[ -x /usr/sbin/slurmd ]] || need+=(slurmd)
[[ -x /usr/bin/sbatch ]] || need+=(slurm-client)
[[ -x /usr/sbin/munged ]] || need+=(munge)
if ((${#need[@]})); then
    say "installing ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
fi

# a fresh cluster every time: no job or node state of an earlier one comes back
rm -rf "$STATE"/spool
mkdir -p "$STATE"/spool/ctld "$STATE"/spool/d "$STATE"/log
rm -f "$STATE"/*.pid

# ---- munge
install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
install -d -o munge -g munge -m 0755 /run/munge
if [[ ! -s /etc/munge/munge.key ]]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
rm -f /run/munge/munged.pid
runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/munged.pid \
    --log-file=/var/log/munge/munged.log --force
for _ in $(seq 50); do [[ -s /run/munge/munged.pid ]] && break; sleep 0.1; done
cp /run/munge/munged.pid "$STATE"/munged.pid
munge -n | unmunge >/dev/null || { say "munge does not work"; tail -20 /var/log/munge/munged.log; exit 1; }

# ---- slurm.conf: the node's real CPUs and memory
if [[ -e $CONF ]] && ! grep -qF "$MARK" "$CONF"; then
    say "$CONF exists and was not written by this script: refusing to overwrite it"
    exit 1
fi
cpus=$(nproc)
mem_total=$(awk '/^MemTotal:/ {print int($2 / 1024)}' /proc/meminfo)
real_memory=$((mem_total * 95 / 100))
mkdir -p /etc/slurm
cat > "$CONF" <<CONF
$MARK ($(date -u +%FT%TZ)); ci/slurm-down.sh leaves it
ClusterName=bpmpipe
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$STATE/spool/ctld
SlurmdSpoolDir=$STATE/spool/d
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=pmi2
SwitchType=switch/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=300
KillWait=10
MailProg=/bin/true
SlurmctldTimeout=30
SlurmdTimeout=60
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$real_memory State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF

# ---- daemons (both daemonize and write their pid files)
/usr/sbin/slurmctld -i
/usr/sbin/slurmd -N "$NODE"
for name in slurmctld slurmd; do
    for _ in $(seq 100); do [[ -s $STATE/$name.pid ]] && break; sleep 0.1; done
    alive "$STATE/$name.pid" || { say "$name did not start"; tail -20 "$STATE/log/$name.log"; exit 1; }
done

# ---- wait for the node to be idle
for _ in $(seq 120); do
    state=$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null || true)
    if [[ $state == idle ]]; then
        printf 'slurm-up: node %s idle (%s CPUs, RealMemory %s MB) in %s ms; pids: munged %s, slurmctld %s, slurmd %s\n' \
            "$NODE" "$cpus" "$real_memory" "$((($(date +%s%N) - started) / 1000000))" \
            "$(cat "$STATE"/munged.pid)" "$(cat "$STATE"/slurmctld.pid)" "$(cat "$STATE"/slurmd.pid)"
        exit 0
    fi
    sleep 0.5
done
say "node $NODE not idle after 60 s (state: ${state:-none})"
sinfo -N -l || true
tail -20 "$STATE"/log/slurmctld.log "$STATE"/log/slurmd.log || true
exit 1
