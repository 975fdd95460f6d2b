#!/bin/sh
# A real single-node Slurm on this machine (Debian's slurm-wlm and munge), the study of this
# folder submitted through it by `coupler study --executor slurm`, waited for, collected, then the
# shipped route's coupled cells the same way (`coupler route --executor slurm`); the
# daemons are stopped afterwards (only the ones this script started, by their pid files).
#   make slurm-test         (needs root: apt-get, daemons; about 2 min, and the route's cells after: 3-6 min)
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PY="$ROOT/.venv/bin/python"
WORK=$(mktemp -d /tmp/slurm-test.XXXXXX)
missing=""
for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing
fi
HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
mkdir -p "$WORK/spool/ctld" "$WORK/spool/d" "$WORK/munge" /run/munge
chown munge:munge "$WORK/munge" /run/munge
# Everything this machine needs and nothing else: no cgroups (proctrack/linuxproc), no
# accounting database (completed jobs go to a jobcomp text file, which this script prints).
cat > "$WORK/slurm.conf" <<CONF
ClusterName=local
SlurmctldHost=$HOST
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$WORK/spool/ctld
SlurmdSpoolDir=$WORK/spool/d
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$WORK/jobcomp.txt
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$WORK/slurm.conf"
stop() {
    for f in slurmd slurmctld; do [ -f "$WORK/$f.pid" ] && kill "$(cat "$WORK/$f.pid")" 2>/dev/null || true; done
    [ -f "$WORK/munged.pid" ] && kill "$(cat "$WORK/munged.pid")" 2>/dev/null || true
    sleep 1
    echo "daemons stopped; logs and configuration in $WORK"
}
trap stop EXIT
munged --socket=/run/munge/munge.socket.2 --pid-file="$WORK/munged.pid" --log-file="$WORK/munge/munged.log" \
    --seed-file="$WORK/munge/seed" --force
slurmctld
slurmd
for i in $(seq 60); do sinfo -h -o %t | grep -q idle && break; sleep 1; done
echo "== sinfo"; sinfo
rm -rf "$HERE/runs" "$HERE/slurm" "$HERE/study.csv" "$HERE"/study_*.png "$HERE/study.html"
echo "== coupler study --executor slurm"
"$PY" -m coupler study "$HERE" --executor slurm | tee "$WORK/submit.txt"
JOB=$(sed -n 's/.*submitted as job \([0-9]*\).*/\1/p' "$WORK/submit.txt")
[ -n "$JOB" ] || { echo "no job submitted"; exit 1; }
echo "== squeue (while it runs)"
squeue
for i in $(seq 600); do [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] && break; sleep 2; [ $((i % 15)) = 0 ] && squeue -h; done
echo "== job records (jobcomp/filetxt: no accounting database here, so no sacct)"
cat "$WORK/jobcomp.txt"
echo "== task output"
cat "$HERE"/slurm/*.out
echo "== coupler study collect"
"$PY" -m coupler study collect "$HERE"
cut -d, -f1-5,13,14,25 "$HERE/study.csv"
grep -q ',done,' "$HERE/study.csv" && [ "$(grep -c ',done,' "$HERE/study.csv")" = 2 ]
# The shipped route's coupled cells as a job array (docs/route.md): `coupler route --executor slurm`
# submits the cells it lacks and says so; run again once the array has left the queue, it reads the
# done cells and either answers or submits the cells a resampled range needs (at most three rounds).
echo "== coupler route --executor slurm (cases/route_overland)"
cp -r "$ROOT/cases/route_overland" "$WORK/route"
for round in 1 2 3; do
    "$PY" -m coupler route "$WORK/route" --executor slurm --cells "$WORK/cells" --out "$WORK/route_out" \
        | tee "$WORK/route_$round.txt"
    grep -q "submitted to Slurm" "$WORK/route_$round.txt" || break
    for i in $(seq 900); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 2; done
done
grep -q '"coupled"' "$WORK/route_out/summary.json"
