#!/usr/bin/env bash
# Build the libFuzzer targets (clang, ASan + UBSan, build-fuzz/) and run each for a fixed budget.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default: 120 s; all four targets)
#
# Targets: fuzz_config (INI text + includes + --set), fuzz_run_file (run.h5 reader),
# fuzz_run_append (run.h5 writer as resume uses it: open_append, truncate_to, appends, read back),
# fuzz_checkpoint (checkpoint reader, engine state, resume's Simulation). Seed corpora: the
# recipes' .ini files, and a real run.h5 and its checkpoints from a short run of the fuzz build's
# own shearcell (plus "SCED" inputs, which switch the file targets to structure-aware edits; see
# fuzz/fuzz_run_file.cpp). The corpus grows in build-fuzz/fuzz-corpus/ from run to run.
# Crashes, timeouts and out-of-memory inputs are written to fuzz/crashes/ (libFuzzer restarts
# after each within the budget); the script exits 1 if this run added any. Re-run one: build-fuzz/bin/fuzz_run_file fuzz/crashes/<file>.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
budget=${1:-120}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(fuzz_config fuzz_run_file fuzz_run_append fuzz_checkpoint)

# --- packages: the project's own, plus clang and its runtime (libFuzzer, sanitizers).
"$root/scripts/setup.sh" clang-14 libclang-rt-14-dev hdf5-tools >/dev/null
clangxx=$(command -v clang++-14 || command -v clang++)
clangc=$(command -v clang-14 || command -v clang)

# --- build
build="$root/build-fuzz"
CC=$clangc CXX=$clangxx cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHEARCELL_FUZZ=ON \
  -DSHEARCELL_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target shearcell "${targets[@]}"

# allocator_may_return_null: a size libhdf5 reads from a damaged file and asks malloc for (2^56 B)
# fails as under a normal allocator, and libhdf5 reports the error; our own allocations are
# guarded before they are made (a std::bad_alloc escaping would still be a finding).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:max_malloc_fill_size=0:quarantine_size_mb=16:malloc_context_size=10:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export SHEARCELL_NO_FSYNC=1
# libhdf5 leaks a few hundred bytes on some malformed files (allocations with no frame of ours in
# the stack; seen with fuzz_checkpoint): not ours to fix, so not reported.
supp="$build/lsan.supp"
echo "leak:libhdf5_serial.so" >"$supp"
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$supp}

# --- seed corpora (made once per build directory)
seeds="$build/fuzz-seeds"
if [[ ! -f "$seeds/.done" ]]; then
  echo "fuzz: making seed corpora in $seeds"
  rm -rf "$seeds"
  mkdir -p "$seeds"/{fuzz_config,fuzz_run_file,fuzz_run_append,fuzz_checkpoint,runs}
  find "$root/recipes" -name '*.ini' | sort | while read -r f; do
    cp "$f" "$seeds/fuzz_config/$(echo "${f#"$root"/recipes/}" | tr / _)"
  done
  printf '[particles]\nn = 100\n--set\ntop.omega=3\nbottom.mode=stress\n' >"$seeds/fuzz_config/with-set.ini"
  printf 'include = ../configs/typical.ini\ninclude = nested.ini\n[run]\nseed = 3\n' >"$seeds/fuzz_config/includes.ini"
  # Two short real runs: glued particles with snapshots, and a stress-controlled bottom wall.
  common=(--set particles.n=150 --set cell.height=3 --set run.duration=0.04 --set run.checkpoint_every=0.02 --set output.snapshot_dt=0.02
          --set output.ybins=3 --set output.rbins=2 --set output.profile_window=0.02 --set output.profile_dt=0.01)
  "$build/bin/shearcell" run "$root/recipes/configs/typical.ini" "${common[@]}" --set top.glued=5 \
    --out "$seeds/runs/glued" >/dev/null
  "$build/bin/shearcell" run "$root/recipes/configs/typical.ini" "${common[@]}" --set bottom.mode=stress \
    --out "$seeds/runs/stress" >/dev/null
  for run in glued stress; do
    cp "$seeds/runs/$run/run.h5" "$seeds/fuzz_run_file/$run-run.h5"
    # The same file laid out contiguously and uncompressed: small, so mutations hit metadata.
    h5repack -f NONE -l CONTI "$seeds/runs/$run/run.h5" "$seeds/fuzz_run_file/$run-run-contiguous.h5"
    for c in "$seeds/runs/$run"/checkpoints/ckpt-*.h5; do cp "$c" "$seeds/fuzz_checkpoint/$run-$(basename "$c")"; done
  done
  # The writer's target starts from the reader's files (raw run files, as the writer left them).
  cp "$seeds"/fuzz_run_file/*-run.h5 "$seeds/fuzz_run_append/"
  # Structure-aware inputs: "SCED" + bytes that choose the edits.
  for t in fuzz_run_file fuzz_run_append fuzz_checkpoint; do
    for i in 1 2 3 4 5 6 7 8; do
      { printf 'SCED'; head -c $((32 * i)) /dev/urandom; } >"$seeds/$t/edits-$i"
    done
  done
  touch "$seeds/.done"
fi

# --- dictionary for the config parser: sections, keys and the words the values use.
dict="$build/fuzz_config.dict"
{
  for s in run cell particles top bottom side inner outer output; do echo "\"[$s]\""; done
  "$build/bin/shearcell" keys | awk 'NR > 1 && $1 ~ /\./ {split($1, k, "."); print "\"" k[2] " = \""}' | sort -u
  for w in include couette periodic fixed oscillating stress top bottom inner outer nan inf 1e308 -0 0x1p3 "--set"; do
    echo "\"$w\""
  done
} >"$dict"

# --- run
crashes="$root/fuzz/crashes"
mkdir -p "$crashes"
stamp=$(mktemp)
status=0
summary=()
for t in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$t"
  mkdir -p "$corpus"
  log="$build/$t.log"
  extra=()
  [[ $t == fuzz_config ]] && extra+=(-dict="$dict" -max_len=4096)
  [[ $t != fuzz_config ]] && extra+=(-max_len=400000)
  echo "fuzz: $t for ${budget}s (log: $log)"
  : >"$log"
  start=$SECONDS
  execs=0
  sessions=0
  # libFuzzer stops at the first crash; start it again (same corpus) until the budget is spent.
  # (Its -fork mode would go on by itself, but restarts the process every few seconds, and the
  # HDF5 targets spend most of a second just starting.)
  while ((budget - (SECONDS - start) > 5)); do
    session="$build/$t.session.log"
    set +e
    "$build/bin/$t" -max_total_time=$((budget - (SECONDS - start))) -timeout=30 -rss_limit_mb=2560 \
      -artifact_prefix="$crashes/$t-" -print_final_stats=1 "${extra[@]}" "$corpus" "$seeds/$t" >"$session" 2>&1
    rc=$?
    set -e
    cat "$session" >>"$log"
    n=$(grep -oE 'stat::number_of_executed_units: [0-9]+' "$session" | awk '{print $2}' | tail -1 || true)
    [[ -n $n ]] || n=$(grep -oE '^#[0-9]+' "$session" | tail -1 | tr -d '#' || true)
    execs=$((execs + ${n:-0}))
    sessions=$((sessions + 1))
    ((rc == 0)) && break
  done
  rm -f "$session"
  secs=$((SECONDS - start))
  new=$(find "$crashes" -maxdepth 1 -type f -name "$t-*" -newer "$stamp" | wc -l)
  cov=$(grep -oE 'cov: [0-9]+' "$log" | awk '{print $2}' | sort -n | tail -1 || true)
  files=$(find "$corpus" -type f | wc -l)
  summary+=("$t: ${secs}s, $execs executions in $sessions session(s), coverage ${cov:-?} edges, corpus $files inputs, $new new crash(es)")
  ((new == 0)) || status=1
done
rm -f "$stamp"
# Scratch directories of fuzz processes that died on a crash (their atexit cleanup never ran).
for d in /dev/shm/shearcell-fuzz-* "${TMPDIR:-/tmp}"/shearcell-fuzz-*; do
  [[ -d $d ]] || continue
  pid=${d##*-}
  kill -0 "$pid" 2>/dev/null || rm -rf "$d"
done
printf 'fuzz: %s\n' "${summary[@]}"
if ((status)); then
  echo "fuzz: new crashes in $crashes:"
  find "$crashes" -maxdepth 1 -type f -newer "$build/fuzz-seeds/.done" -name 'fuzz_*' | sort
fi
exit $status
