#!/usr/bin/env bash
# Install the Debian packages shearcell needs (idempotent). Run as root (or with sudo).
# Extra package names on the command line are installed too (scripts/fuzz.sh: clang and its runtime).
# python3-ase, python3-meshio and libxdmf-dev (+ libxml2-dev, its headers need it) are the readers
# tests/test_particle_export.cpp checks the exports with (~100-150 MB with their dependencies; not
# paraview, 440 MB, nor python3-vtk9, 150 MB: the Xdmf3 library and meshio cover them).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libhdf5-dev hdf5-tools libeigen3-dev nlohmann-json3-dev libgsl-dev libfftw3-dev libboost-program-options-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-h5py python3-matplotlib python3-numpy snakemake
  python3-ase python3-meshio libxdmf-dev libxml2-dev
  "$@"
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq "${missing[@]}"
fi
echo "setup: all packages present"
