#!/usr/bin/env bash
# Two builds of `shearcell` compared on the same state at the same time: both resume one run
# directory (a copy each) side by side, one per core, then again with the cores swapped; the
# printed ratio B/A is the geometric mean of the two placements' rate ratios. On a shared VM the
# rate drifts by 10-30 % within minutes and one core can be slower than the other; a ratio
# measured concurrently and with swapped placement is steady to a few per cent where
# back-to-back runs are not (docs/performance.md, "How to measure"). The two runs share the last-level cache, so
# a state whose working set is about the cache's size (N ~ 3e4 here) is measured under pressure
# and its ratio is noisier.
#
#   bench/ab.sh A_BIN B_BIN RUN_DIR UNTIL [B_RUN_DIR]  # e.g. build-main/bin/shearcell build/bin/shearcell /tmp/warm 12
#
# RUN_DIR: a run directory (e.g. from `shearcell run ... --out RUN_DIR`); it is not modified.
# B_RUN_DIR: B resumes this one instead, e.g. the same run written by B itself when the two builds
# write different run files (a new storage layout: the same state, each in its own format).
# UNTIL: the simulated time each resume runs to. Rates are collisions per CPU second of each
# resume (startup included: make UNTIL long enough for it not to matter).
set -euo pipefail
[[ $# == 4 || $# == 5 ]] || { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
A=$1 B=$2 DIR=$3 UNTIL=$4 DIR_B=${5:-$3}
for b in "$A" "$B"; do [[ -x $b ]] || { echo "ab.sh: $b is not an executable" >&2; exit 2; }; done
for d in "$DIR" "$DIR_B"; do [[ -d $d ]] || { echo "ab.sh: $d is not a run directory" >&2; exit 2; }; done
command -v jq >/dev/null || { echo "ab.sh: needs jq" >&2; exit 2; }
command -v taskset >/dev/null || { echo "ab.sh: needs taskset (Debian package util-linux)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "ab.sh: needs /usr/bin/time (Debian package time)" >&2; exit 2; }
export SHEARCELL_NO_FSYNC=1
info_out=$("$A" info "$DIR" --json 2>&1) || { echo "ab.sh: $info_out" >&2; exit 2; }
t_dir=$(jq .time <<<"$info_out")
awk -v u="$UNTIL" -v t="$t_dir" 'BEGIN {exit !(u + 0 == u && u > t)}' ||
  { echo "ab.sh: UNTIL = $UNTIL must be a time after the run's $t_dir s" >&2; exit 2; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/shearcell-ab.XXXXXX")
trap 'rm -rf "$WORK"' EXIT

# rate BIN CORE TAG: resume a copy of DIR (B: of DIR_B) on CORE; prints collisions per CPU second.
rate() {
  local bin=$1 core=$2 tag=$3 c0 c1 dir=$DIR
  [[ $bin == "$B" ]] && dir=$DIR_B
  cp -r "$dir" "$WORK/$tag"
  c0=$("$bin" info "$WORK/$tag" --json | jq .collisions)
  taskset -c "$core" /usr/bin/time -f "%U %S" -o "$WORK/$tag.time" "$bin" resume "$WORK/$tag" --until "$UNTIL" \
    >"$WORK/$tag.log" 2>&1 || { echo "ab.sh: $bin failed:" >&2; tail -3 "$WORK/$tag.log" >&2; return 1; }
  c1=$("$bin" info "$WORK/$tag" --json | jq .collisions)
  if ((c1 <= c0)); then echo "ab.sh: $DIR is already at or past UNTIL = $UNTIL (no collisions to time)" >&2; return 1; fi
  awk -v c=$((c1 - c0)) '{print c / ($1 + $2)}' "$WORK/$tag.time"
}
pair() {  # pair BIN0 BIN1 TAG: concurrently, BIN0 on core 0 and BIN1 on core 1
  rate "$1" 0 "$3-0" >"$WORK/$3-0.rate" & local p0=$!
  rate "$2" 1 "$3-1" >"$WORK/$3-1.rate" & local p1=$!
  local ok=0
  wait $p0 || ok=1
  wait $p1 || ok=1
  return $ok
}
pair "$A" "$B" first
pair "$B" "$A" second
a1=$(cat "$WORK/first-0.rate") b1=$(cat "$WORK/first-1.rate")
b2=$(cat "$WORK/second-0.rate") a2=$(cat "$WORK/second-1.rate")
awk -v a1="$a1" -v a2="$a2" -v b1="$b1" -v b2="$b2" 'BEGIN {
  printf "A: %.4g, %.4g collisions/CPU s (cores 0, 1)\nB: %.4g, %.4g collisions/CPU s (cores 1, 0)\n", a1, a2, b1, b2
  printf "B/A = %.3f (geometric mean of %.3f and %.3f)\n", sqrt(b1 / a1 * b2 / a2), b1 / a1, b2 / a2 }'
