#!/usr/bin/env bash
# The toppling time of a block on an incline against the rigid block's (issue 15): the regime chart's two
# toppling blocks with a real rock's stiffness at b = 4, 8 and 16 particles
# (Contacts.DISABLED_TopplingTimeApproachesTheRigidBlocksAsTheParticlesShrink, a few minutes on one core;
# not in CI). Figures: docs/VERIFICATION.md, "Block on an incline".
#   scripts/verify_toppling.sh [build dir, default build/ci]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/ci}
OMP_NUM_THREADS=1 "$build/tests/dlsm_verification_tests" --gtest_also_run_disabled_tests \
  --gtest_filter='Contacts.DISABLED_TopplingTimeApproachesTheRigidBlocksAsTheParticlesShrink'
