#!/usr/bin/env bash
# One simulation of the workflow, restartable:
#   simulate.sh [--done FILE] BINDIR DIR CONFIG.ini DURATION REQUEST [section.key=value]...
# - DIR/run.h5 exists and DIR/request matches REQUEST (same physics) -> `shearcell resume DIR
#   --until DURATION` (continues from the newest checkpoint; a longer DURATION extends the run);
# - DIR/run.h5 exists but belongs to another request (the INI or an override changed) -> the old
#   directory is moved aside to DIR.stale-<time> and a new run starts;
# - otherwise `shearcell run CONFIG --set ... --out DIR --until DURATION`.
# On success writes DIR/info.json (`shearcell info --json`), the job's declared output, or FILE
# with --done (a segment of a long simulation: DURATION is then the segment's end; docs/cost.md).
# Exit 75 (SIGTERM/SIGINT: checkpoint written, run stopped) is passed on, so the job counts as
# failed and Slurm or snakemake requeue it; the rerun resumes. A TERM sent to this script is
# forwarded to shearcell, which checkpoints at the next event boundary. The history of every
# attempt (start, resumes, pre-emptions) is kept in DIR/simulate.log. $SIMULATE_STATUS_WALL, if
# set, is a new run's output.status_wall (its status lines' interval in run.log, s).
set -uo pipefail
done_file=""
if [[ ${1:-} == --done ]]; then done_file=$2; shift 2; fi
bindir=$1 dir=$2 config=$3 duration=$4 request=$5
shift 5
done_file=${done_file:-$dir/info.json}
note() { echo "simulate: $*" >&2; [[ -d $dir ]] && echo "$(date '+%F %T') $*" >> "$dir/simulate.log"; return 0; }
sets=()
for kv in "$@"; do sets+=(--set "$kv"); done
[[ -n ${SIMULATE_STATUS_WALL:-} ]] && sets+=(--set "output.status_wall=$SIMULATE_STATUS_WALL")

mkdir -p "$(dirname "$dir")"
if [[ -f $dir/run.h5 && $(cat "$dir/request" 2>/dev/null) != "$request" ]]; then
  stale=$dir.stale-$(date +%Y%m%d-%H%M%S)
  note "$dir holds another configuration; moved to $stale"
  mv "$dir" "$stale"
fi
# A run directory without a checkpoint (killed before its first one) cannot be resumed.
if [[ -f $dir/run.h5 ]] && ! ls "$dir"/checkpoints/ckpt-*.h5 >/dev/null 2>&1; then
  note "$dir has no checkpoint yet; starting it again"
  rm -rf "$dir"
fi

if [[ -f $dir/run.h5 ]]; then
  note "resuming $dir until t = $duration s"
  cmd=("$bindir/shearcell" resume "$dir" --until "$duration")
else
  mkdir -p "$dir"
  printf '%s\n' "$request" > "$dir/request"
  note "new run $dir ($config, until t = $duration s)"
  cmd=("$bindir/shearcell" run "$config" "${sets[@]}" --set "run.duration=$duration" --out "$dir")
fi
rm -f "$dir/info.json" "$done_file"  # info.json: the run reached its scene's duration
"${cmd[@]}" &
child=$!
trap 'kill -TERM $child 2>/dev/null' TERM INT
wait $child
status=$?
# `wait` returns early (status > 128) when a trapped signal arrives: wait for shearcell's own exit.
while ((status > 128)) && kill -0 $child 2>/dev/null; do wait $child; status=$?; done
if ((status > 128)); then
  wait $child 2>/dev/null
  s=$?
  ((s != 127)) && status=$s
fi
trap - TERM INT
if ((status == 75)); then
  note "$dir pre-empted (checkpoint written, exit 75); rerun to resume"
  exit 75
fi
((status == 0)) || { note "$dir: shearcell failed with exit status $status"; exit $status; }
what="done at t = $duration s"
[[ $done_file == "$dir/info.json" ]] || what="at t = $duration s: segment $(basename "$done_file") done"
"$bindir/shearcell" info "$dir" --json > "$done_file.tmp" && mv "$done_file.tmp" "$done_file" && note "$dir $what"
