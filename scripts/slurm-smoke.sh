#!/usr/bin/env bash
# A single-node Slurm on localhost, the recipes' Slurm profile, and pre-emption, end to end:
#   1. installs slurm-wlm and munge if missing; starts munged (unless running), slurmctld and
#      slurmd with a minimal slurm.conf (one node with 2 CPUs, no accounting, no cgroups);
#   2. makes the smoke figure gb through recipes/profiles/slurm and checks PNG, PDF and data;
#   3. runs docs/tutorial.md (scripts/tutorial.py), whose Slurm block runs only where Slurm
#      answers: here, so its transcript is checked too (SLURM_SMOKE_TUTORIAL=--transcript
#      rewrites the page's transcripts instead, the Slurm block's included);
#   4. pre-emption: submits one longer simulation, sends it `scancel --signal=TERM --full` once
#      it has run a while, checks that it checkpointed and stopped (exit 75, job failed), reruns
#      the workflow and checks that the run was resumed (same run file, t_start 0, the resume
#      logged, the wall log continued past the stop time) rather than started over;
#   5. stops the daemons it started (also on failure).
#   scripts/slurm-smoke.sh [BINDIR]   (default: builds build/ with scripts/build.sh)
# Work and logs in $SLURM_SMOKE_DIR (default /tmp/shearcell-slurm-smoke). Run as root.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${SLURM_SMOKE_DIR:-/tmp/shearcell-slurm-smoke}
bindir=${1:-}
if [[ -z $bindir ]]; then
  "$root/scripts/build.sh" "$root/build"
  bindir=$root/build/bin
fi
bindir=$(cd "$bindir" && pwd)
say() { echo "slurm-smoke: $*"; }
fail() { echo "slurm-smoke: FAILED: $*" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

rm -rf "$work"
mkdir -p "$work"/{etc,state,spool,log,run,wf}
export SLURM_CONF=$work/etc/slurm.conf
host=$(hostname -s)
mem_mb=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
cat > "$SLURM_CONF" <<EOF
ClusterName=shearcell-smoke
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
MinJobAge=30
KillWait=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

started=()
cleanup() {
  for ((i = ${#started[@]} - 1; i >= 0; i--)); do
    kill "${started[i]}" 2>/dev/null || true
  done
  for p in "${started[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.2; done
  done
  ((${#started[@]})) && say "stopped the daemons it started (pids ${started[*]})"
}
trap cleanup EXIT

if ! pgrep -x munged >/dev/null; then
  [[ -f /etc/munge/munge.key ]] || { mkdir -p /etc/munge; dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null; }
  chown -R munge:munge /etc/munge 2>/dev/null || true
  chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
  if id munge >/dev/null 2>&1; then
    runuser -u munge -- munged --foreground >"$work/log/munged.log" 2>&1 &
  else
    munged --foreground --force >"$work/log/munged.log" 2>&1 &
  fi
  started+=($!)
  for _ in $(seq 50); do munge -n </dev/null >/dev/null 2>&1 && break; sleep 0.2; done
fi
munge -n </dev/null | unmunge >/dev/null || fail "munge does not work"
slurmctld -D -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
started+=($!)
sleep 1
slurmd -D -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
started+=($!)
for _ in $(seq 60); do
  state=$(sinfo -h -o %T 2>/dev/null | head -1)
  [[ $state == idle* ]] && break
  sleep 1
done
[[ $state == idle* ]] || fail "the node did not come up (state '$state'); see $work/log"
say "slurm up: $(sinfo -h -o '%P %D %c %T')"

smk() {  # snakemake through the Slurm profile, working in $work/wf; $until: runs to extend
  (cd "$work/wf" && snakemake -s "$root/recipes/Snakefile" "$@" --profile "$root/recipes/profiles/slurm" \
    --config scale=smoke bindir="$bindir" ${until:+until=$until})
}

# 2. a smoke figure through the profile
say "making results/smoke/figures/gb.png through Slurm"
smk results/smoke/figures/gb.png >"$work/log/gb.log" 2>&1 || fail "workflow failed: $work/log/gb.log"
for ext in png pdf h5; do
  test -s "$work/wf/results/smoke/figures/gb.$ext" || fail "gb.$ext missing"
done
head -c 8 "$work/wf/results/smoke/figures/gb.png" | grep -q PNG || fail "gb.png is not a PNG"
jobs=$(grep -c "Submitted job .* with external jobid" "$work/log/gb.log" || true)
say "gb figure made by $jobs Slurm jobs: $work/wf/results/smoke/figures/gb.png"

# 3. the tutorial, its Slurm block on this cluster (elsewhere the block is skipped)
say "docs/tutorial.md on this Slurm (scripts/tutorial.py ${SLURM_SMOKE_TUTORIAL:-})"
/usr/bin/python3 "$root/scripts/tutorial.py" --bindir "$bindir" --work "$work/tutorial" ${SLURM_SMOKE_TUTORIAL:-} \
  >"$work/log/tutorial.log" 2>&1 || fail "the tutorial failed: $work/log/tutorial.log"
! grep -q ": skipped (" "$work/log/tutorial.log" || fail "the tutorial skipped a block: $work/log/tutorial.log"
say "$(grep -E '^tutorial: (ok|rewrote)' "$work/log/tutorial.log")"

# 4. pre-emption: a simulation long enough to be stopped (the smoke gb (b) run, extended)
scene=results/smoke/runs/gb-b
run=$work/wf/$scene
long=${SLURM_SMOKE_DURATION:-10}
rm -f "$run/info.json"
say "pre-emption: extending $scene to t = $long s as a Slurm job"
until=gb-b:$long smk "$scene/info.json" --restart-times 0 >"$work/log/preempt-1.log" 2>&1 &
smk_pid=$!
jobid=""
for _ in $(seq 120); do
  jobid=$(squeue -h -o '%i %j %T' | awk '$2 ~ /simulate/ && $3 == "RUNNING" {print $1; exit}')
  [[ -n $jobid ]] && break
  sleep 1
done
[[ -n $jobid ]] || fail "the simulation job did not start; see $work/log/preempt-1.log"
t_end_of() {  # the run file's t_end, read under its commit lock (also while the job writes it)
  PYTHONPATH="$root/python" /usr/bin/python3 -c "
import sys, shearcell
with shearcell.open_run_file(sys.argv[1]) as f: print(f.attrs['t_end'])" "$run/run.h5" 2>/dev/null || echo 0
}
t_before=$(t_end_of)
# Stopped once the job has made progress (a quarter of what it has left), not after a fixed sleep:
# a fast machine may finish the whole job within any fixed wait.
target=$(/usr/bin/python3 -c "print($t_before + 0.25 * ($long - $t_before))")
for _ in $(seq 600); do
  squeue -h -j "$jobid" -o '%T' 2>/dev/null | grep -q RUNNING \
    || fail "job $jobid ended before it could be pre-empted (at t = $(t_end_of) s); raise SLURM_SMOKE_DURATION (now $long s)"
  /usr/bin/python3 -c "import sys; sys.exit(not ($(t_end_of) >= $target))" && break
  sleep 0.5
done
say "scancel --signal=TERM --full $jobid (run file at t = $t_before s before the job, $(t_end_of) s now)"
scancel --signal=TERM --full "$jobid"
wait "$smk_pid" && fail "the first workflow should fail (job pre-empted)" || true
grep -q "pre-empted (checkpoint written, exit 75)" "$run/simulate.log" \
  || fail "no pre-emption in $run/simulate.log"
t_stop=$(/usr/bin/python3 -c "import h5py; print(h5py.File('$run/run.h5','r').attrs['t_end'])")
ckpt=$(ls "$run/checkpoints" | tail -1)
say "job $jobid stopped at t = $t_stop s (< $long), newest checkpoint $ckpt"
/usr/bin/python3 -c "import sys; sys.exit(not ($t_before < $t_stop < $long))" \
  || fail "stop time $t_stop not between $t_before and $long"
[[ ! -f $run/info.json ]] || fail "info.json of a stopped run"

say "rerunning the workflow: the simulation must resume from t = $t_stop s"
until=gb-b:$long smk "$scene/info.json" >"$work/log/preempt-2.log" 2>&1 \
  || fail "the rerun failed: $work/log/preempt-2.log"
tail -n 2 "$run/simulate.log" | grep -q "resuming $scene" || fail "the rerun did not resume"
say "history of the run ($run/simulate.log):"
sed 's/^/    /' "$run/simulate.log"
/usr/bin/python3 - "$run/run.h5" "$t_stop" "$long" <<'PY' || fail "the run file does not show a continuation"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
t_stop, t_end = float(sys.argv[2]), float(sys.argv[3])
t = f["log/walls/t"][()]
assert f.attrs["t_start"] == 0.0, "the run was started again"
assert abs(f.attrs["t_end"] - t_end) < 1e-9, f"t_end {f.attrs['t_end']} != {t_end}"
assert np.all(np.diff(t) >= 0), "wall log not in time order"
assert (t < t_stop).sum() > 0 and (t > t_stop).sum() > 0, "no records on both sides of the stop"
print(f"slurm-smoke: run file continuous from t = 0 to {t_end} s through the stop at {t_stop:.4f} s: "
      f"{len(t)} wall records ({(t < t_stop).sum()} before, {(t >= t_stop).sum()} after)")
PY
say "checkpoints now: $(ls "$run/checkpoints" | tr '\n' ' ')"
say "OK"
