#!/usr/bin/env bash
# Sets up (Debian packages), builds with warnings as errors, and runs the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cmake --preset ci
cmake --build --preset ci -j "$(nproc)"
ctest --preset ci
