#!/usr/bin/env bash
# Install, build and run the test suite (the default label; `scripts/test.sh slow` runs the long
# physics stress tests instead, `scripts/test.sh all` both).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build"
label=${1:-default}
cd "$root/build"
case "$label" in
  all) ctest --output-on-failure -j2 --timeout 1500 ;;
  *) ctest --output-on-failure -j2 --timeout 1500 -L "^$label\$" ;;
esac
