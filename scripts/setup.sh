#!/usr/bin/env bash
# Install the Debian packages shearcell needs (idempotent). Run as root (or with sudo).
# Extra package names on the command line are installed too (scripts/fuzz.sh: clang and its runtime).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libhdf5-dev hdf5-tools libeigen3-dev libgsl-dev libfftw3-dev libboost-program-options-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-h5py python3-matplotlib python3-numpy snakemake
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
