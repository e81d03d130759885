#!/bin/bash
# run_slurm.sh AIRHYBRID SOURCE_DIR — a real Slurm on this machine (docs/studies.md, section 4):
# starts munged, slurmctld and slurmd with a generated one-node slurm.conf (this host, its
# CPUs), all state, keys, sockets and logs in a temporary directory; submits
# scenarios/studies/quick.lua through `airhybrid sweep --slurm DIR --submit` (a job array of
# shards and the dependent merge job); waits for both; checks the merged file equals a local
# `-j 2` run byte for byte.  The daemons it started are stopped by their PIDs, also when a
# step fails (trap).  Needs root (SlurmUser=root) and Debian's slurm-wlm and munge.
set -euo pipefail
AH=$(realpath "$1")
SRC=$(realpath "$2")
STUDY=$SRC/scenarios/studies/quick.lua
TIMEOUT=${AH_SLURM_TIMEOUT:-300} # s for the jobs, on a loaded machine
for p in munged mungekey slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v "$p" >/dev/null || { echo "run_slurm: $p is not installed (slurm-wlm, munge)"; exit 1; }
done
[ "$(id -u)" = 0 ] || { echo "run_slurm: needs root (SlurmUser=root in the generated slurm.conf)"; exit 1; }

W=$(mktemp -d "${TMPDIR:-/tmp}/ah_slurm.XXXXXX")
chmod 755 "$W"
pids=()
cleanup() {
    st=$?
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do
        for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null || true
    done
    if [ $st -ne 0 ]; then
        for f in "$W"/*.log "$W"/jobs/*.log; do
            [ -f "$f" ] && { echo "---- $f"; tail -n 30 "$f"; }
        done
    fi
    rm -rf "$W"
    exit $st
}
trap cleanup EXIT INT TERM

# munge: a key of our own, a socket of our own
mungekey --create --keyfile="$W/munge.key" 2>/dev/null || dd if=/dev/urandom of="$W/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$W/munge.key"
munged --foreground --force --key-file="$W/munge.key" --socket="$W/munge.socket" \
    --pid-file="$W/munged.pid" --log-file="$W/munged.log" --seed-file="$W/munge.seed" \
    >>"$W/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 100); do [ -S "$W/munge.socket" ] && break; sleep 0.1; done
[ -S "$W/munge.socket" ] || { echo "run_slurm: munged did not start"; exit 1; }

host=$(hostname -s)
cpus=$(nproc)
port=$((20000 + RANDOM % 20000))
mkdir -p "$W/state" "$W/spool" "$W/jobs"
cat >"$W/slurm.conf" <<EOF
ClusterName=airhybrid-ci
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$W/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
MinJobAge=600
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd.log
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$W/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" >>"$W/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >>"$W/slurmd.log" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 1 120); do
    state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
    case $state in idle*) break ;; esac
    sleep 0.5
done
case $state in idle*) echo "run_slurm: slurmctld and slurmd up, node $host idle ($cpus CPUs)" ;;
*) echo "run_slurm: the node did not become idle (state '$state')"; exit 1 ;; esac

# the local reference, then the same study through Slurm
"$AH" sweep "$STUDY" -j 2 --out "$W/local.csv" --quiet
(cd "$W" && "$AH" sweep "$STUDY" --slurm "$W/jobs" --shards 3 -j 1 --out "$W/merged.csv" --submit) \
    | tee "$W/submit.out"
array=$(sed -n 's/.*job array \([0-9][0-9]*\).*/\1/p' "$W/submit.out")
merge=$(sed -n 's/.*merge job \([0-9][0-9]*\).*/\1/p' "$W/submit.out")
[ -n "$array" ] && [ -n "$merge" ] || { echo "run_slurm: no job ids in the output of --submit"; exit 1; }
end=$((SECONDS + TIMEOUT))
while [ -n "$(squeue -h -j "$array,$merge" 2>/dev/null)" ]; do
    [ $SECONDS -lt $end ] || { echo "run_slurm: the jobs did not finish in $TIMEOUT s"; squeue; exit 1; }
    sleep 1
done
for j in "$array" "$merge"; do
    scontrol show job "$j" | grep -o 'JobState=[A-Z]*' | sort -u | sed "s/^/run_slurm: job $j: /"
done
[ -f "$W/merged.csv" ] || { echo "run_slurm: the merge job wrote no $W/merged.csv"; exit 1; }
if cmp "$W/local.csv" "$W/merged.csv"; then
    echo "run_slurm: the merged result of $(grep -vc '^#' "$W/merged.csv") lines equals the local -j 2 run byte for byte"
else
    diff "$W/local.csv" "$W/merged.csv" | head -n 10
    echo "run_slurm: the merged result differs from the local run"
    exit 1
fi
