#!/usr/bin/env bash
# Installs every build and test dependency of dlsm from Debian 12 packages. Idempotent.
set -euo pipefail
pkgs=(
  build-essential cmake ninja-build pkg-config
  libtomlplusplus-dev libcli11-dev libfmt-dev libeigen3-dev libnanoflann-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libhdf5-dev libhwy-dev
  python3-numpy python3-matplotlib python3-vtk9 pybind11-dev python3-dev python3-pytest
  clang libclang-rt-14-dev libomp-14-dev
  libopenmpi-dev openmpi-bin libhdf5-openmpi-dev
)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
