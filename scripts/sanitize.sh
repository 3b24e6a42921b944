#!/usr/bin/env bash
# Build everything with GCC's AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/, the
# CMake preset asan-ubsan: SHEARCELL_SANITIZE=ON, RelWithDebInfo) and run the whole default test
# suite under it. Tests that spawn shearcell / shearcell-analyze run the sanitized programs too.
#
#   scripts/sanitize.sh [extra ctest arguments, e.g. -R test_cli]
#
# Any sanitizer report aborts the process (abort_on_error, halt_on_error), so it fails its test.
# Leaks are checked (detect_leaks=1); the suppressions written below cover only allocations that
# libhdf5 keeps for the life of the process, never ours. Prints the build and test durations.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-asan"
"$root/scripts/setup.sh" >/dev/null

t0=$(date +%s)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHEARCELL_SANITIZE=ON \
  -DSHEARCELL_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"
t1=$(date +%s)

supp="$build/lsan.supp"
cat >"$supp" <<'EOF'
# libhdf5 keeps free lists and its library-wide state until exit.
leak:libhdf5_serial.so
EOF
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$supp}

status=0
ctest --test-dir "$build" -L '^default$' -j2 --output-on-failure --timeout 1500 "$@" || status=$?
t2=$(date +%s)
echo "sanitize: build $((t1 - t0)) s, default test suite under ASan + UBSan $((t2 - t1)) s (wall clock)"
exit $status
