#!/usr/bin/env bash
# Install every Debian package lbdem needs to build, test and plot (idempotent: installs only
# what is missing; uses sudo only when not root). Works on a bare Debian 12 with apt.
set -euo pipefail

packages=(
  g++ cmake make pkg-config git
  libeigen3-dev libfmt-dev libcli11-dev libtomlplusplus-dev
  libvtk9-dev libhdf5-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy python3-matplotlib python3-vtk9
  clang-format
)
# Peers for side-by-side benchmarks (tools/bench_vs_lammps.sh); not needed by the build.
if [[ "${LBDEM_SETUP_PEERS:-0}" == 1 ]]; then
  packages+=(lammps openmpi-bin)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
