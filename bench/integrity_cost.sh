#!/usr/bin/env bash
# What the run file's integrity costs (docs/performance.md, "Checksums and the chunk map"): the
# same run written by a build without chunk checksums or chunk map (OLD) and by this one (NEW).
#   - writing: bench/ab.sh, each build resuming its own copy of the run side by side on the two
#     cores and again swapped (collisions per CPU second; the ratio NEW/OLD);
#   - reading: NEW's `shearcell-analyze stress` over the whole wall log of each file, alternating,
#     REPEAT times each (wall-log records per second of CPU; best of the repeats);
#   - size: bytes of run.h5 (and NEW's run.h5.chunks).
#
#   bench/integrity_cost.sh OLD_BUILD NEW_BUILD [UNTIL]   # e.g. /work/wt-old/build build 20
#
# The two run files hold the same records bit for bit (checked with h5diff). UNTIL: simulated time
# of the runs (default 20 s of the default cell: ~5e5 wall records); the resumes of ab.sh go on
# to 1.25 UNTIL. REPEAT (default 5).
set -euo pipefail
[[ $# == 2 || $# == 3 ]] || { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
OLD=$1/bin NEW=$2/bin UNTIL=${3:-20} REPEAT=${REPEAT:-5}
here=$(cd "$(dirname "$0")" && pwd)
for b in "$OLD/shearcell" "$NEW/shearcell" "$NEW/shearcell-analyze"; do
  [[ -x $b ]] || { echo "integrity_cost: $b is not an executable" >&2; exit 2; }
done
command -v h5diff >/dev/null || { echo "integrity_cost: needs h5diff (Debian package hdf5-tools)" >&2; exit 2; }
export SHEARCELL_NO_FSYNC=1
WORK=$(mktemp -d "${TMPDIR:-/tmp}/shearcell-integrity.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
: >"$WORK/empty.ini"
settings=(--set run.seed=3 --set run.checkpoint_every=5 --set run.checkpoint_wall=0)
"$OLD/shearcell" run "$WORK/empty.ini" "${settings[@]}" --out "$WORK/old" --until "$UNTIL" >/dev/null 2>&1
"$NEW/shearcell" run "$WORK/empty.ini" "${settings[@]}" --out "$WORK/new" --until "$UNTIL" >/dev/null 2>&1
for g in /log/walls /series /profiles /controller; do
  h5diff -q "$WORK/old/run.h5" "$WORK/new/run.h5" "$g" >/dev/null ||
    { echo "integrity_cost: $g differs between the two builds' run files" >&2; exit 1; }
done
records=$(h5dump -H -d /log/walls/t "$WORK/new/run.h5" | sed -n 's/.*DATASPACE  SIMPLE { ( \([0-9]*\) ).*/\1/p')

echo "== writing (resume from t = $UNTIL s to $(awk -v u="$UNTIL" 'BEGIN {print 1.25 * u}') s, each build its own run file)"
"$here/ab.sh" "$OLD/shearcell" "$NEW/shearcell" "$WORK/old" "$(awk -v u="$UNTIL" 'BEGIN {print 1.25 * u}')" "$WORK/new"

echo "== reading ($records wall records, stress over the whole log, best of $REPEAT)"
best() { sort -g | head -1; }
for k in $(seq "$REPEAT"); do
  for f in old new; do
    /usr/bin/time -f "%U %S" -o "$WORK/t" "$NEW/shearcell-analyze" stress "$WORK/$f/run.h5" --from 0 --summary json >/dev/null
    awk '{print $1 + $2}' "$WORK/t" >>"$WORK/$f.cpu"
  done
done
t_old=$(best <"$WORK/old.cpu") t_new=$(best <"$WORK/new.cpu")
awk -v n="$records" -v a="$t_old" -v b="$t_new" 'BEGIN {
  printf "without checksums: %.3g records/s (%.3f s CPU)\nwith checksums:    %.3g records/s (%.3f s CPU)\nratio %.3f\n",
         n / a, a, n / b, b, a / b }'

echo "== size"
s_old=$(stat -c %s "$WORK/old/run.h5") s_new=$(stat -c %s "$WORK/new/run.h5") s_map=$(stat -c %s "$WORK/new/run.h5.chunks")
awk -v a="$s_old" -v b="$s_new" -v m="$s_map" -v n="$records" 'BEGIN {
  printf "run.h5 %d -> %d B (%.4f x, %.2f -> %.2f B per wall record); run.h5.chunks %d B\n", a, b, b / a, a / n, b / n, m }'
