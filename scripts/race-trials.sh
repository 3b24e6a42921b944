#!/usr/bin/env bash
# Race trials (docs/reliability.md): two `shearcell run` processes started into the same run
# directory with a random delay between them, again and again. Each trial must end with exactly
# one of them running to its end (exit 0) and the other refused (exit 2, "in use"); the survivor's
# run is then resumed further and must equal, bit for bit, an uninterrupted run to the same end.
# Prints one line per trial and a summary; exits 1 if any trial fails.
#
# usage: scripts/race-trials.sh [--trials N] [--seed S] [--build DIR] [--work DIR]
#   --trials N   number of trials (default 50)
#   --seed S     seed of the random delays (default 1): same seed, same trials
#   --build DIR  build directory holding bin/shearcell (default: build)
#   --work DIR   where the runs go (default: a fresh temporary directory, removed on success)
set -euo pipefail

trials=50 seed=1 build=build work=""
while (($#)); do
  case "$1" in
    --trials) trials="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "race-trials: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
bin="$build/bin/shearcell"
[[ -x "$bin" ]] || { echo "race-trials: $bin not found (build it, or give --build DIR)" >&2; exit 2; }
/usr/bin/python3 -c "import h5py, numpy" 2>/dev/null || { echo "race-trials: needs python3-h5py (scripts/setup.sh)" >&2; exit 2; }
export SHEARCELL_NO_FSYNC=1
keep_work=1
if [[ -z "$work" ]]; then work=$(mktemp -d /tmp/shearcell-race-trials.XXXXXX); keep_work=0; fi
mkdir -p "$work"
config="$work/empty.ini"
: >"$config"
settings=(--set run.seed=7 --set run.checkpoint_every=0.05 --set run.checkpoint_wall=0)
RANDOM=$seed

# The reference: one uninterrupted run to the survivors' final time.
"$bin" run "$config" "${settings[@]}" --out "$work/reference" --until 1.2 >/dev/null 2>&1

# Every dataset of two run files equal (h5py, array by array).
same_run() {
  /usr/bin/python3 - "$1" "$2" <<'EOF'
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
bad = []
def visit(name, obj):
    if isinstance(obj, h5py.Dataset):
        if name not in b or not np.array_equal(obj[()], b[name][()], equal_nan=obj.dtype.kind == "f"):
            bad.append(name)
a.visititems(visit)
print("same" if not bad else "differs: " + ",".join(bad[:3]))
EOF
}

failed=0
printf '%-6s %-8s %-6s %-6s %-10s %s\n' trial delay_ms first second resumed result
for ((k = 1; k <= trials; ++k)); do
  d="$work/trial-$k"
  # 0 .. 0.4 s: during the first one's packing, its first checkpoint or its run (about 1 s)
  delay_ms=$((RANDOM % 400))
  "$bin" run "$config" "${settings[@]}" --out "$d" --until 1 >"$work/a-$k.log" 2>&1 &
  pa=$!
  sleep "$(printf '0.%03d' "$delay_ms")"
  "$bin" run "$config" "${settings[@]}" --out "$d" --until 1 >"$work/b-$k.log" 2>&1 &
  pb=$!
  sa=0; wait $pa || sa=$?
  sb=0; wait $pb || sb=$?
  result=ok
  if ! { [[ $sa == 0 && $sb == 2 ]] || [[ $sa == 2 && $sb == 0 ]]; }; then
    result="FAIL: exit statuses $sa and $sb"
  else
    loser="$work/b-$k.log"; [[ $sa == 2 ]] && loser="$work/a-$k.log"
    grep -q "in use" "$loser" || result="FAIL: the refusal does not say 'in use': $(head -c 200 "$loser")"
  fi
  resumed=-
  if [[ $result == ok ]]; then
    resumed=0; "$bin" resume "$d" --until 1.2 >"$work/r-$k.log" 2>&1 || resumed=$?
    if [[ $resumed != 0 ]]; then
      result="FAIL: resume exit $resumed"
    else
      cmp=$(same_run "$d/run.h5" "$work/reference/run.h5")
      [[ $cmp == same ]] || result="FAIL: $cmp"
    fi
  fi
  printf '%-6s %-8s %-6s %-6s %-10s %s\n' "$k" "$delay_ms" "$sa" "$sb" "$resumed" "$result"
  [[ $result == ok ]] || failed=$((failed + 1))
  [[ $result == ok ]] && rm -rf "$d"
done
echo "race-trials: $((trials - failed)) of $trials trials: one run, one refusal, the survivor resumed bit for bit"
if ((failed)); then
  echo "race-trials: runs kept in $work" >&2
  exit 1
fi
((keep_work)) || rm -rf "$work"
