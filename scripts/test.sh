#!/usr/bin/env bash
# Sets up (Debian packages), builds with warnings as errors, and runs the test suite; then runs the fast tests
# again under AddressSanitizer + UndefinedBehaviorSanitizer (preset asan) and each fuzzer for FUZZ_SECONDS
# seconds (default 60, see scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
# Idle OpenMP threads sleep instead of spinning: on a shared or busy 2-core machine a spinning barrier waits for
# whole scheduler slices (docs/PERFORMANCE.md); results do not depend on it.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
./scripts/setup.sh
cmake --preset ci
cmake --build --preset ci -j "$(nproc)"
ctest --preset ci

start=$SECONDS
# The asan test preset runs the unit and verification tiers (labels); the example and slow runs are left out,
# and three long runs whose code paths other tests exercise under the sanitizers too: the regime chart's
# eight blocks and the table drop (Contacts.*, 460 s and 100 s under the sanitizers) and the free block
# turned by 90 degrees (LargeKinematics.*, 318 s, the last test to finish).
cmake --preset asan
cmake --build --preset asan -j "$(nproc)"
ctest --preset asan -j "$(nproc)"
echo "test.sh: asan build and tests took $((SECONDS - start)) s"
start=$SECONDS
FUZZ_SECONDS="${FUZZ_SECONDS:-60}" ./scripts/fuzz.sh
echo "test.sh: fuzz build and runs took $((SECONDS - start)) s"
