#!/usr/bin/env bash
# A single-node Slurm on localhost, the recipes' Slurm profile, and pre-emption, end to end:
#   1. installs slurm-wlm and munge if missing; starts munged (unless running), slurmctld and
#      slurmd with a minimal slurm.conf (one node with 2 CPUs, no accounting, no cgroups);
#   2. makes the smoke figure gb through recipes/profiles/slurm and checks PNG, PDF and data;
#   3. runs docs/tutorial.md (scripts/tutorial.py), whose Slurm block runs only where Slurm
#      answers: here, so its transcript is checked too (SLURM_SMOKE_TUTORIAL=--transcript
#      rewrites the page's transcripts instead, the Slurm block's included);
#   4. pre-emption: submits one longer simulation (gb-b to t = $SLURM_SMOKE_DURATION s, default
#      200, as a new run writing a status line to its run.log every second), sends it
#      `scancel --signal=TERM --full` once those lines show a quarter of it done, checks that it
#      checkpointed and stopped (exit 75, job failed), reruns the workflow and checks that the run
#      was resumed (same run file, t_start 0, the resume logged, the wall log continued past the
#      stop time) rather than started over;
#   5. stops what it started, also on failure: the background snakemake (its Slurm jobs
#      cancelled), then the daemons.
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
smk_pid=""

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
tree() {  # pid $1 and its descendants, deepest first
  local c
  for c in $(pgrep -P "$1" 2>/dev/null); do tree "$c"; done
  echo "$1"
}
alive() {  # whether any of the pids runs
  local p
  for p in "$@"; do kill -0 "$p" 2>/dev/null && return 0; done
  return 1
}
cleanup() {
  # a background snakemake still polling (a failed step), which would poll a stopped controller
  # for ever: stop it and its subshells (TERM: it cancels its jobs), then any job left on this
  # private cluster, before the daemons go
  if [[ -n $smk_pid ]] && kill -0 "$smk_pid" 2>/dev/null; then
    local pids p
    pids=$(tree "$smk_pid")
    for p in $pids; do kill -TERM "$p" 2>/dev/null || true; done
    for _ in $(seq 60); do alive $pids || break; sleep 0.5; done
    for p in $pids; do kill -KILL "$p" 2>/dev/null || true; done
    say "stopped the background snakemake (pids $(echo $pids))"
  fi
  if command -v squeue >/dev/null && ((${#started[@]})); then
    for j in $(squeue -h -o %i 2>/dev/null); do scancel "$j" 2>/dev/null || true; done
  fi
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

smk() {  # snakemake through the Slurm profile, working in $work/wf; $until: runs to extend;
         # $status_wall: a new run's status interval (output.status_wall)
  (cd "$work/wf" && snakemake -s "$root/recipes/Snakefile" "$@" --profile "$root/recipes/profiles/slurm" \
    --config scale=smoke bindir="$bindir" ${until:+until=$until} ${status_wall:+status_wall=$status_wall})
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

# 4. pre-emption: a simulation long enough to be stopped (the smoke gb (b) run, extended), run
#    afresh so that its run.log gets a status line every second (output.status_wall = 1; a resume
#    would keep the stored interval, 30 s off a terminal). Its progress is read from those lines:
#    the run file's t_end moves only at checkpoints (every 600 s of wall clock at this scale).
scene=results/smoke/runs/gb-b
run=$work/wf/$scene
long=${SLURM_SMOKE_DURATION:-200}
rm -rf "$run"
say "pre-emption: gb-b to t = $long s as a new Slurm job, a status line every second"
status_wall=1 until=gb-b:$long smk "$scene/info.json" --restart-times 0 >"$work/log/preempt-1.log" 2>&1 &
smk_pid=$!
jobid=""
for _ in $(seq 120); do
  jobid=$(squeue -h -o '%i %j %T' | awk '$2 ~ /simulate/ && $3 == "RUNNING" {print $1; exit}')
  [[ -n $jobid ]] && break
  kill -0 "$smk_pid" 2>/dev/null || fail "the workflow ended before its job started; see $work/log/preempt-1.log"
  sleep 1
done
[[ -n $jobid ]] || fail "the simulation job did not start; see $work/log/preempt-1.log"
status_t() {  # simulated time of the run's newest status line, 0 before the first
  local t
  t=$(grep -o 'shearcell: t = [0-9.e+-]*' "$run/run.log" 2>/dev/null | tail -1 | awk '{print $4}') || true
  echo "${t:-0}"
}
ended() {  # why the job cannot be stopped any more, empty while it runs
  local end
  end=$(grep -o 'shearcell: end at t = [0-9.e+-]* s' "$run/run.log" 2>/dev/null | tail -1) || true
  if [[ -n $end ]]; then echo "its run finished (${end#shearcell: })"
  elif ! squeue -h -j "$jobid" -o %T 2>/dev/null | grep -q RUNNING; then echo "it is no longer running"
  fi
}
# Stopped once a quarter of the run is done, by its own status lines.
target=$(/usr/bin/python3 -c "print(0.25 * $long)")
reached=""
for _ in $(seq 600); do
  why=$(ended)
  [[ -z $why ]] || fail "job $jobid ended before it could be pre-empted: $why; raise SLURM_SMOKE_DURATION (now $long s)"
  if /usr/bin/python3 -c "import sys; sys.exit(not ($(status_t) >= $target))"; then reached=1; break; fi
  sleep 0.5
done
[[ -n $reached ]] || fail "job $jobid did not reach t = $target s in 300 s (its run.log says t = $(status_t) s)"
t_before=$(status_t)
say "scancel --signal=TERM --full $jobid (its run.log's status line: t = $t_before s)"
if ! out=$(scancel --signal=TERM --full "$jobid" 2>&1) || [[ $out == *"Invalid job id"* ]]; then
  fail "job $jobid ended before it could be pre-empted ($(ended)); scancel said: $out"
fi
wait "$smk_pid" && fail "the first workflow should fail (job pre-empted)" || true
smk_pid=""
grep -q "pre-empted (checkpoint written, exit 75)" "$run/simulate.log" \
  || fail "no pre-emption in $run/simulate.log ($(ended))"
t_stop=$(/usr/bin/python3 -c "import h5py; print(h5py.File('$run/run.h5','r').attrs['t_end'])")
ckpt=$(ls "$run/checkpoints" | tail -1)
say "job $jobid stopped at t = $t_stop s (< $long), newest checkpoint $ckpt"
/usr/bin/python3 -c "import sys; sys.exit(not ($t_before <= $t_stop < $long))" \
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
