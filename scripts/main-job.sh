#!/usr/bin/env bash
# The main job on a fresh machine: install, build, run a short typical-cell simulation and
# print its summary. Output in runs/main/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build"
out=$root/runs/main
mkdir -p "$out"
"$root/build/bin/shearcell" run "$root/recipes/configs/typical.ini" --set run.duration=2 --out "$out"
echo "main job: run in $out"
