#!/usr/bin/env bash
# Long-run soak of the typical Couette cell with 100 glued particles and the oscillating bottom
# (reliability issue, part 4; not a CI test). Builds Release into BUILD (default build-soak), then
#  1. the program path: `shearcell run` with the full wall log, stopped half-way (--until) and
#     continued with `shearcell resume`, against a straight run of the same length: the run files
#     must be identical (h5diff) and the event counts equal; every wall and glued contact must be
#     in the wall log; reports run.h5 and checkpoint sizes and bytes per event;
#  2. the soak driver (bench/soak.cpp) for EVENTS events in chunks of CHUNK: overlaps, escape,
#     contacts on their walls, NaN, angular-momentum and energy balances after every chunk, a
#     checkpoint/destroy/load half-way and a bit-for-bit comparison with the uninterrupted run.
# Writes everything to LOG (default OUT/soak.log); exits non-zero on any violated invariant.
#
#   scripts/soak.sh                       # 1e8 events
#   EVENTS=1e7 PROGRAM_DURATION=2 scripts/soak.sh
# Variables: EVENTS (1e8), CHUNK (1e6), VERIFY_CHUNKS (3), PROGRAM_DURATION (simulated s of the
# program path, 8 = ~1e7 events; 0 skips it), OUT (BUILD/soak-out), BUILD, LOG, STAGES ("program driver").
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD:-$root/build-soak}
out=${OUT:-$build/soak-out}
events=${EVENTS:-1e8}
chunk=${CHUNK:-1e6}
verify=${VERIFY_CHUNKS:-3}
duration=${PROGRAM_DURATION:-8}
stages=${STAGES:-program driver}
config=$root/recipes/configs/typical.ini
mkdir -p "$out"
log=${LOG:-$out/soak.log}
: >"$log"
say() { echo "$*" | tee -a "$log"; }
fail() {
  say "soak.sh: FAIL: $*"
  exit 1
}

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j2 --target shearcell soak >/dev/null
say "soak.sh: $(date -u +%FT%TZ) on $(hostname), build $build, git $(git -C "$root" rev-parse --short HEAD)"

cpu_of() { # seconds of user+sys CPU of the last `/usr/bin/time -f %U %S` output file
  awk '{print $1 + $2}' "$1"
}

if [[ " $stages " == *" program "* && "$duration" != "0" ]]; then
  keys=(--set top.glued=100 --set bottom.mode=oscillating --set output.log_walls=all
        --set run.duration="$duration" --set run.checkpoint_wall=0)
  half=$(python3 -c "print(repr($duration / 2))")
  rm -rf "$out/straight" "$out/split"
  say "soak.sh: program path: typical.ini ${keys[*]}"
  SECONDS=0
  /usr/bin/time -f "%U %S %M" -o "$out/straight.time" \
    "$build/bin/shearcell" run "$config" "${keys[@]}" --out "$out/straight" 2>>"$log" ||
    fail "straight run exited $?"
  "$build/bin/shearcell" run "$config" "${keys[@]}" --out "$out/split" --until "$half" 2>>"$log" ||
    fail "first half exited $?"
  "$build/bin/shearcell" resume "$out/split" 2>>"$log" || fail "resume exited $?"
  "$build/bin/shearcell" info "$out/straight" --json >"$out/straight.json"
  "$build/bin/shearcell" info "$out/split" --json >"$out/split.json"
  cpu=$(cpu_of "$out/straight.time")
  peak_kib=$(awk '{print $3}' "$out/straight.time")
  python3 - "$out" "$cpu" "$peak_kib" <<'EOF' | tee -a "$log"
import json, os, sys
out, cpu, peak = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
a = json.load(open(os.path.join(out, "straight.json")))
b = json.load(open(os.path.join(out, "split.json")))
ev = a["events"]
walls = sum(ev[k] for k in ("wall_top", "wall_bottom", "wall_inner", "wall_outer", "glued"))
size = os.path.getsize(os.path.join(out, "straight", "run.h5"))
ck = sorted(os.listdir(os.path.join(out, "straight", "checkpoints")))
ck_size = os.path.getsize(os.path.join(out, "straight", "checkpoints", ck[-1]))
print(f"program: t = {a['time']} s, {ev['total']} events ({walls} wall+glued contacts), "
      f"{ev['total'] / cpu:.4g} events/s CPU incl. output ({cpu:.1f} s CPU), peak RSS {peak / 1024:.1f} MiB")
print(f"program: run.h5 {size} bytes = {size / ev['total']:.2f} B/event = {size / walls:.2f} B/logged contact; "
      f"wall log {a['wall_log_length']} rows, series {a['series_length']}, profiles {a['profile_windows']}; "
      f"checkpoint {ck[-1]} {ck_size} bytes ({len(ck)} kept)")
bad = []
if a["wall_log_length"] != walls: bad.append(f"wall log has {a['wall_log_length']} rows for {walls} contacts")
drop = ("stale",)  # a resumed queue holds none of the old stale predictions
if {k: v for k, v in a["events"].items() if k not in drop and k != "total"} != \
   {k: v for k, v in b["events"].items() if k not in drop and k != "total"}:
    bad.append(f"split run's events {b['events']} differ from the straight run's {a['events']}")
for k in ("time", "wall_log_length", "series_length", "profile_windows"):
    if a[k] != b[k]: bad.append(f"{k}: straight {a[k]}, split {b[k]}")
print("program: split (run --until half, resume) vs straight: " + ("; ".join(bad) if bad else "same event counts and table lengths"))
sys.exit(1 if bad else 0)
EOF
  [[ ${PIPESTATUS[0]} -eq 0 ]] || fail "program path"
  # The whole run file, dataset by dataset and attribute by attribute.
  if h5diff -q "$out/straight/run.h5" "$out/split/run.h5" >>"$log" 2>&1; then
    say "program: h5diff straight/run.h5 split/run.h5: identical"
  else
    h5diff -r "$out/straight/run.h5" "$out/split/run.h5" 2>&1 | head -20 >>"$log" || true
    fail "the resumed run file differs from the straight one (h5diff above)"
  fi
  say "program: done in ${SECONDS} s wall clock"
fi

if [[ " $stages " == *" driver "* ]]; then
  say "soak.sh: driver: $events events, chunks of $chunk"
  set +e
  /usr/bin/time -f "%U %S %M" -o "$out/driver.time" \
    "$build/bin/soak" --config "$config" --events "$events" --chunk "$chunk" --verify-chunks "$verify" \
    --dir "$out/driver" | tee -a "$log"
  rc=${PIPESTATUS[0]}
  set -e
  [[ -f "$out/driver.time" ]] && say "driver: $(awk '{printf "%.1f s CPU, peak RSS %.1f MiB", $1 + $2, $3 / 1024}' "$out/driver.time")"
  [[ $rc -eq 0 ]] || fail "soak driver exited $rc"
fi
say "soak.sh: PASS"
