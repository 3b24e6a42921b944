#!/usr/bin/env bash
# Install the Debian packages shearcell needs (idempotent). Run as root (or with sudo).
# Extra package names on the command line are installed too (scripts/fuzz.sh: clang and its runtime).
# python3-ase, python3-meshio, libxdmf-dev (+ libxml2-dev, its headers need it) and ParaView
# (paraview + python3-paraview: pvbatch, its Xdmf3 reader) are the readers
# tests/test_particle_export.cpp checks the exports with. ParaView is ~440 MB: it is installed
# without its recommended packages (about 1.5 min on a fresh machine).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libhdf5-dev hdf5-tools libeigen3-dev nlohmann-json3-dev libgsl-dev libfftw3-dev libboost-program-options-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-h5py python3-matplotlib python3-numpy snakemake
  python3-ase python3-meshio libxdmf-dev libxml2-dev
  "$@"
)
lean=(paraview python3-paraview)
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
missing=() missing_lean=()
for p in "${packages[@]}"; do installed "$p" || missing+=("$p"); done
for p in "${lean[@]}"; do installed "$p" || missing_lean+=("$p"); done
if ((${#missing[@]} + ${#missing_lean[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  if ((${#missing[@]})); then $SUDO apt-get install -y -qq "${missing[@]}"; fi
  if ((${#missing_lean[@]})); then $SUDO apt-get install -y -qq --no-install-recommends "${missing_lean[@]}"; fi
fi
echo "setup: all packages present"
