#!/usr/bin/env bash
# Whole-run benchmark of the `shearcell` program: prints ONE table (scene, N, phi, collisions,
# events, wall seconds, collisions/s, events/s, peak memory, bytes per particle, against the
# goals of the performance issue), then the wall log's overhead and its bytes on disk per logged
# collision. Results and the goals: docs/performance.md.
#
# Each scene is first started with a short warm-up run (`shearcell run`, which also packs the
# initial state) and then timed while it goes on (`shearcell resume --until`): the timed part is
# the event loop with the program's usual observers, without the packing. Rates are per CPU
# second (user + system) of the timed part, which a shared machine disturbs less than the wall
# clock; the wall seconds are printed too. Collisions (pair + wall + glued) and events come from
# `shearcell info DIR --json` before and after. Scenes run one at a time. "couette-bare" is the
# Couette cell with no wall log and the series and profiles sampled only every 0.5 s: the engine
# inside the program, against which the observers' cost is given (goal: the full program >= 0.8x).
#
#   bench/run_table.sh                  # every scene, build/bin/shearcell
#   SHEARCELL=build-bench/bin/shearcell SCALE=0.2 ONLY='periodic' bench/run_table.sh
#
# SHEARCELL: the program; SCALE: factor on every timed duration (1 gives ~1e6 collisions per
# scene); ONLY: extended regex on the scene names; KEEP=1 keeps the run directories; REPEAT=R
# times each scene's timed part R times, each from a copy of the same warm-up state, and reports
# the run with the least CPU time (on a shared VM a neighbour's load only ever slows a run, so
# the fastest of a few is the steadiest estimate of the program's own rate; the spread of the
# R CPU times is printed to standard error).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BIN=${SHEARCELL:-$ROOT/build/bin/shearcell}
SCALE=${SCALE:-1}
ONLY=${ONLY:-.}
REPEAT=${REPEAT:-1}
[[ $REPEAT =~ ^[1-9][0-9]*$ ]] || { echo "run_table.sh: REPEAT = '$REPEAT': must be a whole number >= 1" >&2; exit 2; }
export SHEARCELL_NO_FSYNC=1  # the checkpoints' fsync measures the disk, not the engine
[[ -x $BIN ]] || { echo "run_table.sh: $BIN is not an executable (build first, or set SHEARCELL)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "run_table.sh: needs /usr/bin/time (Debian package time)" >&2; exit 2; }
command -v jq >/dev/null || { echo "run_table.sh: needs jq" >&2; exit 2; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/shearcell-table.XXXXXX")
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT

PERIODIC="cell.geometry=periodic particles.d_min=1 particles.d_max=1 particles.epsilon=1 particles.mu=0"
WIDE="particles.n=5000 cell.r_inner=5 cell.r_outer=15"
# name | N | phi | warm-up (s simulated) | timed (s simulated, ~1e6 collisions) | overrides
SCENES=(
  "periodic|2048|0.40|2.0|5.0|$PERIODIC particles.n=2048 cell.nu=0.40"
  "periodic|2048|0.50|1.0|2.4|$PERIODIC particles.n=2048 cell.nu=0.50"
  "periodic|32000|0.40|0.2|0.31|$PERIODIC particles.n=32000 cell.nu=0.40"
  "periodic|1000000|0.40|0.0005|0.08|$PERIODIC particles.n=1000000 cell.nu=0.40"
  "couette-bare|2000|0.40|1.0|5.5|output.log_walls=none output.series_dt=0.5 output.profile_dt=0.5"
  "couette|2000|0.40|1.0|5.5|output.log_walls=none"
  "couette+log|2000|0.40|1.0|5.5|output.log_walls=all"
  "wide|5000|0.40|0.5|3.5|$WIDE"
  "oscillating|2000|0.40|0.2|2.0|bottom.mode=oscillating"
  "stress|2000|0.40|0.5|1.8|bottom.mode=stress"
)

# Field of `/usr/bin/time -v` output.
tv() { sed -n "s/^[[:space:]]*$2: //p" "$1" | head -1; }
# Elapsed "h:mm:ss" or "m:ss.ss" in seconds.
elapsed() { tv "$1" 'Elapsed (wall clock) time (h:mm:ss or m:ss)' | awk -F: '{s = 0; for (i = 1; i <= NF; ++i) s = 60 * s + $i; print s}'; }
info() { "$BIN" info "$1" --json; }

# The timed part, REPEAT times from copies of the warm-up state; leaves the fastest run (least
# CPU time) in DIR and its /usr/bin/time report in DIR.time.
timed_runs() {
  local dir=$1 t_end=$2 best="" cpus=() r cpu try=$1
  if ((REPEAT > 1)); then cp -r "$dir" "$dir.warm"; try=$dir.try; fi
  for ((r = 1; r <= REPEAT; ++r)); do
    if ((REPEAT > 1)); then rm -rf "$try"; cp -r "$dir.warm" "$try"; fi
    /usr/bin/time -v -o "$dir.try.time" "$BIN" resume "$try" --until "$t_end" >"$dir.log" 2>&1 || return 1
    cpu=$(awk -v u="$(tv "$dir.try.time" 'User time (seconds)')" -v s="$(tv "$dir.try.time" 'System time (seconds)')" \
          'BEGIN {print u + s}')
    cpus+=("$cpu")
    if [[ -z $best ]] || awk -v a="$cpu" -v b="$best" 'BEGIN {exit !(a < b)}'; then
      best=$cpu
      mv "$dir.try.time" "$dir.time"
      if ((REPEAT > 1)); then rm -rf "$dir"; mv "$try" "$dir"; fi
    fi
  done
  rm -rf "$dir.try" "$dir.try.time" "$dir.warm"
  ((REPEAT == 1)) || echo "run_table.sh: $key: CPU s of the $REPEAT timed runs: ${cpus[*]} (the least is reported)" >&2
}

declare -A RATE RSS BYTES_RUN LOG FAILED CPU
rows=()
for spec in "${SCENES[@]}"; do
  IFS='|' read -r name n phi warm timed keys <<<"$spec"
  key="$name/$n/$phi"
  [[ $key =~ $ONLY ]] || continue
  dir="$WORK/${key//\//_}"
  sets=()
  for k in $keys; do sets+=(--set "$k"); done
  timed=$(awk -v t="$timed" -v s="$SCALE" 'BEGIN {printf "%.6g", t * s}')
  t_end=$(awk -v a="$warm" -v b="$timed" 'BEGIN {printf "%.17g", a + b}')
  echo "run_table.sh: $key: warm-up ${warm} s, timed ${timed} s simulated" >&2
  if ! /usr/bin/time -v -o "$dir.warm.time" "$BIN" run "" "${sets[@]}" --set "run.duration=$warm" --out "$dir" \
         >"$dir.warm.log" 2>&1 ||
     ! i0=$(info "$dir") ||
     ! s0=$(stat -c %s "$dir/run.h5") ||
     ! timed_runs "$dir" "$t_end" ||
     ! i1=$(info "$dir"); then
    echo "run_table.sh: $key failed:" >&2
    tail -3 "$dir.log" "$dir.warm.log" 2>/dev/null | sed 's/^/    /' >&2
    FAILED[$key]=1
    rows+=("$name|$n|$phi|n/a|n/a|n/a|n/a|n/a|n/a|n/a|n/a|n/a")
    continue
  fi
  s1=$(stat -c %s "$dir/run.h5")
  c=$(($(jq .collisions <<<"$i1") - $(jq .collisions <<<"$i0")))
  e=$(($(jq .events.total <<<"$i1") - $(jq .events.total <<<"$i0")))
  LOG[$key]=$(($(jq .wall_log_length <<<"$i1") - $(jq .wall_log_length <<<"$i0")))
  BYTES_RUN[$key]=$((s1 - s0))
  wall=$(elapsed "$dir.time")
  cpu=$(awk -v u="$(tv "$dir.time" 'User time (seconds)')" -v s="$(tv "$dir.time" 'System time (seconds)')" \
        'BEGIN {print u + s}')
  setup=$(elapsed "$dir.warm.time")
  rss=$(tv "$dir.time" 'Maximum resident set size (kbytes)')
  rss_setup=$(tv "$dir.warm.time" 'Maximum resident set size (kbytes)')
  CPU[$key]=$cpu
  RATE[$key]=$(awk -v c="$c" -v t="$cpu" 'BEGIN {print c / t}')
  RSS[$key]=$rss
  row=$(awk -v name="$name" -v n="$n" -v phi="$phi" -v c="$c" -v e="$e" -v wall="$wall" -v cpu="$cpu" \
            -v setup="$setup" -v rss="$rss" -v rss0="$rss_setup" 'BEGIN {
    printf "%s|%d|%s|%.3g|%.3g|%.1f|%.1f|%.3g|%.3g|%.0f|%.0f|%.1f / %.0f", name, n, phi, c, e, wall, cpu, c / cpu, e / cpu,
           rss / 1024, rss * 1024 / n, setup, rss0 / 1024}')
  rows+=("$row")
done

# Goals of the issue: the ratio measured/goal (>= 1 met), or "-" when a reference is missing.
ref() { [[ -n ${RATE[$1]:-} ]] && echo "${RATE[$1]}" || echo ""; }
ratio() { [[ -n $1 && -n $2 ]] && awk -v a="$1" -v b="$2" -v g="$3" 'BEGIN {printf "%.2f", a / b / g}' || echo "-"; }
goal_of() {
  local key=$1 r=${RATE[$1]:-} base
  base=$(ref periodic/2048/0.40)
  case $key in
    periodic/2048/0.40) echo ">= 1.2e6/s|$(ratio "$r" 1 1.2e6)" ;;
    periodic/2048/0.50) echo ">= 1.6e6/s|$(ratio "$r" 1 1.6e6)" ;;
    periodic/32000/0.40) echo ">= 0.7 x N=2048|$(ratio "$r" "$base" 0.7)" ;;
    periodic/1000000/0.40)
      local bpp=""
      [[ -n ${RSS[$key]:-} ]] && bpp=$(awk -v r="${RSS[$key]}" 'BEGIN {printf "%.2f", 400 / (r * 1024 / 1e6)}')
      echo ">= 0.6 x N=2048, <= 400 B/particle|$(ratio "$r" "$base" 0.6), ${bpp:--}" ;;
    couette/2000/0.40) echo ">= 0.5 x periodic|$(ratio "$r" "$base" 0.5)" ;;
    couette+log/2000/0.40)
      local off=${CPU[couette/2000/0.40]:-} on=${CPU[$key]:-}
      if [[ -n $off && -n $on ]]; then
        echo "log overhead <= 15%|$(awk -v a="$on" -v b="$off" 'BEGIN {x = 100 * (a / b - 1); printf "%+.0f%% (%s)", x, x <= 15 ? "met" : "missed"}')"
      else echo "log overhead <= 15%|-"; fi ;;
    *) echo "-|-" ;;
  esac
}

{
  echo "scene|N|phi|collisions|events|wall s|CPU s|collisions/s|events/s|peak MB|bytes/particle|setup s / MB|goal|measured/goal"
  for row in "${rows[@]}"; do
    IFS='|' read -r name n phi _ <<<"$row"
    echo "$row|$(goal_of "$name/$n/$phi")"
  done
} | column -t -s '|'

echo
a=couette+log/2000/0.40 b=couette/2000/0.40
if [[ -n ${LOG[$a]:-} && -n ${LOG[$b]:-} && ${LOG[$a]} -gt 0 ]]; then
  awk -v on="${BYTES_RUN[$a]}" -v off="${BYTES_RUN[$b]}" -v n="${LOG[$a]}" -v ca="${CPU[$a]}" -v cb="${CPU[$b]}" 'BEGIN {
    printf "wall log: %d records; run.h5 grew %d B with the log, %d B without: %.1f B per logged collision on disk\n",
           n, on, off, (on - off) / n
    printf "wall log: CPU %.2f s with, %.2f s without: overhead %+.1f%% (goal <= 15%%)\n", ca, cb, 100 * (ca / cb - 1)}'
fi
if [[ -n ${RSS[periodic/1000000/0.40]:-} && -n ${RSS[periodic/2048/0.40]:-} ]]; then
  awk -v big="${RSS[periodic/1000000/0.40]}" -v small="${RSS[periodic/2048/0.40]}" 'BEGIN {
    printf "memory: %.0f B per particle at N = 1e6 (%.0f B marginal, from the N = 2048 run)\n",
           big * 1024 / 1e6, (big - small) * 1024 / (1e6 - 2048)}'
fi
a=couette+log/2000/0.40 b=couette-bare/2000/0.40
if [[ -n ${CPU[$a]:-} && -n ${CPU[$b]:-} ]]; then
  awk -v ca="${CPU[$a]}" -v cb="${CPU[$b]}" -v cn="${CPU[couette/2000/0.40]:-0}" 'BEGIN {
    printf "observers: CPU %.2f s with all (wall log, series, profiles), %.2f s without log, %.2f s with none (couette-bare):\n", ca, cn, cb
    printf "  program rate %.2f x the bare engine rate (goal >= 0.8: %s); observers %.0f%% of the program time\n",
           cb / ca, (cb / ca >= 0.8 ? "met" : "missed"), 100 * (1 - cb / ca)}'
fi
for k in "${!FAILED[@]}"; do echo "n/a: $k failed (see the messages above)"; done
