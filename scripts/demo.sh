#!/usr/bin/env bash
# Sets up, builds, and runs the bundled uniaxial-compression example; prints where the results are.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)" --target dlsm
out=results/uniaxial
./build/release/apps/dlsm/dlsm run examples/uniaxial/uniaxial.toml --out "$out"
echo "results in $(pwd)/$out (summary.json, history.csv, particles.pvd for ParaView)"
