#!/usr/bin/env bash
# SIGKILL trials (docs/checkpoints.md): runs of the typical cell killed with kill -9 at random
# moments, half of them in the middle of a checkpoint write, then resumed (some killed again)
# until done. Every trial must resume from the newest complete checkpoint there was at the kill
# (so it loses less than run.checkpoint_every of simulated time) and end with a run file and
# final state bit-identical to an uninterrupted run. Prints a table and a summary; exits 1 if
# any trial fails.
#
# usage: scripts/kill-trials.sh [--trials N] [--seed S] [--build DIR] [--work DIR] [--fsync]
#   --trials N   number of trials (default 20; half mid-checkpoint)
#   --seed S     seed of the random kill moments (default 1): same seed, same trials
#   --build DIR  build directory holding bin/shearcell (default: build)
#   --work DIR   where the runs go (default: a fresh temporary directory, removed on success)
#   --fsync      keep fsync on (default: SHEARCELL_NO_FSYNC=1; a kill loses nothing the kernel has)
#
# The mid-checkpoint kills use the test hook SHEARCELL_TEST_CHECKPOINT_PAUSE_MS: the checkpoint
# writer sleeps that long half-way through writing ckpt-N.h5.tmp and again after renaming it,
# and the kill lands at a random moment of the first sleep. The hook never changes what is
# written; it is set only for the process that is killed.
set -euo pipefail

trials=20 seed=1 build=build work="" fsync=0
while (($#)); do
  case "$1" in
    --trials) trials="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --fsync) fsync=1; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "kill-trials: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
bin="$build/bin/shearcell"
[[ -x "$bin" ]] || { echo "kill-trials: $bin not found (build it, or give --build DIR)" >&2; exit 2; }
/usr/bin/python3 -c "import h5py, numpy" 2>/dev/null || { echo "kill-trials: needs python3-h5py (scripts/setup.sh)" >&2; exit 2; }
((fsync)) || export SHEARCELL_NO_FSYNC=1
unset SHEARCELL_TEST_CHECKPOINT_PAUSE_MS
keep_work=1
if [[ -z "$work" ]]; then work=$(mktemp -d /tmp/shearcell-kill-trials.XXXXXX); keep_work=0; fi
mkdir -p "$work"
every=0.04
settings=(--set run.seed=5 --set run.duration=0.4 --set run.checkpoint_every=$every --set run.checkpoint_wall=0
          --set output.profile_window=0.08 --set output.profile_dt=0.01 --set output.snapshot_dt=0.08)
config="$work/empty.ini"
: >"$config"
pause_ms=400
RANDOM=$seed

rand() { echo $((RANDOM % ($2 - $1 + 1) + $1)); }  # integer in [$1, $2]
now_ms() { date +%s%3N; }
has_tmp() { compgen -G "$1/checkpoints/*.h5.tmp" >/dev/null; }
# "seq t" of the newest complete checkpoint (what resume will load), from its file name and t attribute.
newest() {
  /usr/bin/python3 - "$1" <<'EOF'
import glob, os, sys, h5py
files = sorted(glob.glob(os.path.join(sys.argv[1], "checkpoints", "ckpt-*.h5")))
if not files:
    print("0 nan")
else:
    with h5py.File(files[-1], "r") as f:
        print(int(os.path.basename(files[-1])[5:-3]), repr(float(f.attrs["t"])))
EOF
}

# Compares two run directories bit for bit: every dataset and attribute of run.h5 and of the
# newest checkpoint (the final state). Prints "yes" or what differs.
compare() {
  /usr/bin/python3 - "$1" "$2" <<'EOF'
import glob, os, sys, h5py, numpy as np
def items(f):
    out = {}
    def visit(name, obj):
        out[name] = obj
    f.visititems(visit)
    return out
def same_value(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind in "OSU" or b.dtype.kind in "OSU":
        return a.shape == b.shape and a.tolist() == b.tolist()
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
# One engine diagnostic is known to differ after a restart (docs/reliability.md): the count of
# stale queue entries popped (the queue is rebuilt on resume). It is reported, not failed;
# everything else must match bit for bit.
KNOWN = {"u64/totals.stale_events": 0}
notes = []
def diff(pa, pb, checkpoint=False):
    with h5py.File(pa, "r") as a, h5py.File(pb, "r") as b:
        ia, ib = items(a), items(b)
        if sorted(ia) != sorted(ib):
            return "objects differ: " + str(sorted(set(ia) ^ set(ib)))
        for name in [""] + sorted(ia):
            oa, ob = (a, b) if name == "" else (ia[name], ib[name])
            if sorted(oa.attrs) != sorted(ob.attrs):
                return name + ": attributes differ"
            for k in oa.attrs:
                if checkpoint and name == "" and k == "checksum":
                    continue  # covers the known diagnostics too
                if not same_value(oa.attrs[k], ob.attrs[k]):
                    return name + ": attribute " + k + " differs"
            if isinstance(oa, h5py.Dataset):
                va, vb = np.array(oa[()]), np.array(ob[()])
                if checkpoint and name in KNOWN and va.shape == vb.shape:
                    i = KNOWN[name]
                    if va[i] != vb[i]:
                        notes.append(f"{name}[{i}] {va[i]!r} vs {vb[i]!r}")
                    va[i] = vb[i]
                if not same_value(va, vb):
                    return name + ": values differ"
    return None
a, b = sys.argv[1], sys.argv[2]
why = diff(os.path.join(a, "run.h5"), os.path.join(b, "run.h5"))
if why is None:
    ca = sorted(glob.glob(os.path.join(a, "checkpoints", "ckpt-*.h5")))[-1]
    cb = sorted(glob.glob(os.path.join(b, "checkpoints", "ckpt-*.h5")))[-1]
    why = diff(ca, cb, checkpoint=True)
    why = None if why is None else "final checkpoint: " + why
print(("yes" + (" [diagnostics: " + "; ".join(notes) + "]" if notes else "")) if why is None else "no (" + why + ")")
EOF
}

echo "kill-trials: $trials trials, seed $seed, checkpoint_every $every s, runs in $work"
ref="$work/reference"
# Kills "during the run" land at a random moment within 60 % of the time the reference run
# spent after its run file appeared (a fixed window misses fast machines: the run ends first).
"$bin" run "$config" "${settings[@]}" --out "$ref" >"$work/reference.log" 2>&1 &
ref_pid=$!
until [[ -e "$ref/run.h5" ]] || ! kill -0 $ref_pid 2>/dev/null; do sleep 0.005; done
ref_start=$(now_ms)
wait $ref_pid || { echo "kill-trials: the reference run failed:"; cat "$work/reference.log"; exit 1; }
ref_ms=$(( $(now_ms) - ref_start ))
((ref_ms > 20)) || ref_ms=20

printf '%-5s %-6s %-8s %-11s %-16s %-16s %-10s %-6s %s\n' trial kill ms phase "newest at kill" "resumed from" \
  "lost <" kills identical
failures=0 mid=0 total_kills=0
for ((i = 1; i <= trials; i++)); do
  dir="$work/trial-$i"
  rm -rf "$dir"
  want_ckpt=$((i % 2 == 0))
  kills=0 first_line="" ok=1 notes=""
  # Up to two kills per trial: the first as planned, sometimes a second one of the resumed run.
  second=$(( $(rand 0 1) ))
  for attempt in 1 2; do
    ((attempt == 2 && !second)) && break
    if [[ -e "$dir/run.h5" ]]; then cmd=("$bin" resume "$dir"); else cmd=("$bin" run "$config" "${settings[@]}" --out "$dir"); fi
    start=$(now_ms)
    if ((attempt == 1 && want_ckpt)); then
      k=$(rand 2 8) at=$(rand 0 150)
      SHEARCELL_TEST_CHECKPOINT_PAUSE_MS=$pause_ms "${cmd[@]}" >"$dir.log.$attempt" 2>&1 &
      pid=$!
      mkdir -p "$dir"
      for ((seen = 0; seen < k; )); do
        until has_tmp "$dir" || ! kill -0 $pid 2>/dev/null; do sleep 0.002; done
        ((++seen == k)) && break
        while has_tmp "$dir"; do sleep 0.002; done
      done
      sleep "$(printf '0.%03d' "$at")"
    else
      "${cmd[@]}" >"$dir.log.$attempt" 2>&1 &
      pid=$!
      # From the moment the run has a run file (its first checkpoint is written).
      until [[ -e "$dir/run.h5" ]] || ! kill -0 $pid 2>/dev/null; do sleep 0.005; done
      delay=$(rand 0 $((ref_ms * 6 / 10)))
      sleep "$(printf '%d.%03d' $((delay / 1000)) $((delay % 1000)))"
    fi
    phase=run
    has_tmp "$dir" && phase=ckpt-write
    kill_ms=$(( $(now_ms) - start ))
    if kill -9 $pid 2>/dev/null; then
      wait $pid 2>/dev/null || true
      kills=$((kills + 1))
      read -r nseq nt < <(newest "$dir")
      [[ $phase == ckpt-write ]] && mid=$((mid + 1))
      # What resume will load must be that newest one: it prints "skipped" otherwise.
      "$bin" info "$dir" --json >"$dir.info" 2>&1 || { ok=0; notes+=" info failed after kill $kills;"; }
      rt=$(/usr/bin/python3 -c "import json,sys; print(repr(json.load(open(sys.argv[1])).get('checkpoint_time', float('nan'))))" "$dir.info" 2>/dev/null || echo nan)
      if ! /usr/bin/python3 -c "import sys; sys.exit(float('$rt') != float('$nt'))"; then
        ok=0; notes+=" resume point $rt is not the newest checkpoint $nt;"
      fi
      lost=$(/usr/bin/python3 -c "print(f'{float(\"$nt\") + $every - float(\"$rt\"):.3g}')")
      [[ -z $first_line ]] && first_line=$(printf '%-5s %-6s %-8s %-16s %-16s %-10s' "$i" "$kill_ms" "$phase" \
        "#$nseq t=$nt" "t=$rt" "$lost")
      if ((attempt == 1 && want_ckpt)) && [[ $phase != ckpt-write ]]; then notes+=" the kill missed the checkpoint write;"; fi
    else
      wait $pid || { ok=0; notes+=" attempt $attempt exited $? before the kill;"; }
      [[ -z $first_line ]] && first_line=$(printf '%-5s %-6s %-8s %-16s %-16s %-10s' "$i" "-" "finished" "-" "-" "-")
      break
    fi
  done
  if [[ -e "$dir/run.h5" ]]; then
    "$bin" resume "$dir" >"$dir.log.final" 2>&1 || { ok=0; notes+=" final resume failed: $(tail -1 "$dir.log.final");"; }
    grep -q skipped "$dir".log.* && { ok=0; notes+=" a checkpoint was skipped;"; }
  else
    "$bin" run "$config" "${settings[@]}" --out "$dir" >"$dir.log.final" 2>&1 || { ok=0; notes+=" rerun failed;"; }
  fi
  same=$(compare "$ref" "$dir" 2>&1 | tail -1)
  [[ $same == yes* ]] || ok=0
  ((kills > 0)) || { ok=0; notes+=" never killed;"; }
  total_kills=$((total_kills + kills))
  printf '%s %-6s %s%s\n' "$first_line" "$kills" "$same" "${notes:+  !$notes}"
  ((ok)) || failures=$((failures + 1))
done

echo
echo "kill-trials: $trials trials, $total_kills kills ($mid inside a checkpoint write), $failures failed"
echo "  'lost <' is the bound on the simulated time lost: the kill came before the checkpoint after the newest (t + $every s)."
if ((failures == 0)); then
  ((keep_work)) || rm -rf "$work"
  echo "kill-trials: all trials resumed from their newest checkpoint and ended bit-identical to the uninterrupted run"
  exit 0
fi
echo "kill-trials: FAILED (runs kept in $work)"
exit 1
