#!/usr/bin/env bash
# The main job on a fresh machine: install the packages, build, and make the paper's figure `gb`
# at smoke scale end to end (four short simulations -> analyses -> PNG/PDF and the plotted data
# in HDF5) with the recipes' Snakemake workflow. Prints where the figure is.
#   scripts/main-job.sh [SCALE]     (smoke by default; quick takes minutes, paper days)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scale=${1:-smoke}
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build"
cd "$root"
snakemake -s recipes/Snakefile "results/$scale/figures/gb.png" -j"$(nproc)" \
  --config scale="$scale" bindir="$root/build/bin"
for ext in png pdf h5; do
  test -s "results/$scale/figures/gb.$ext" || { echo "main job: results/$scale/figures/gb.$ext missing" >&2; exit 1; }
done
echo "main job: figure gb ($scale scale) in $root/results/$scale/figures/gb.png (also .pdf; plotted data in gb.h5)"
echo "main job: runs in $root/results/$scale/runs/gb-{a,b,c,d}/run.h5"
