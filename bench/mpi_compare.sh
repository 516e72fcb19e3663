#!/bin/sh
# One rank x T threads against P ranks x 1 thread (mpirun; solver/domain.hpp) on the bench block, in one
# run, alternating, so that the shared machine's noise falls on both alike. Prints both reports (state
# digests must agree) and the ratio per pair.
#   bench/mpi_compare.sh [DLSM] [N...]   (default build/release/apps/dlsm/dlsm, n = 40 100)
# Environment: RANKS (2), PAIRS (3), STEPS_40 (300), STEPS_100 (100), STEPS (for other n: 100).
set -eu
DLSM=${1:-build/release/apps/dlsm/dlsm}
[ $# -gt 0 ] && shift
SIZES=${*:-40 100}
RANKS=${RANKS:-2}
PAIRS=${PAIRS:-3}
MPIRUN="mpirun --allow-run-as-root --oversubscribe"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for n in $SIZES; do
  case $n in 40) steps=${STEPS_40:-300} ;; 100) steps=${STEPS_100:-100} ;; *) steps=${STEPS:-100} ;; esac
  k=1
  while [ $k -le "$PAIRS" ]; do
    "$DLSM" bench --n "$n" --steps "$steps" --threads "$RANKS" --json "$tmp/omp.json" >"$tmp/omp.txt" 2>&1
    $MPIRUN -np "$RANKS" "$DLSM" bench --n "$n" --steps "$steps" --threads 1 --json "$tmp/mpi.json" \
      >"$tmp/mpi.txt" 2>&1
    /usr/bin/python3 - "$tmp/omp.json" "$tmp/mpi.json" "$n" "$k" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))[0]
b = json.load(open(sys.argv[2]))[0]
same = "same digest" if a["state_digest"] == b["state_digest"] else "DIGESTS DIFFER"
print(f"n = {sys.argv[3]} pair {sys.argv[4]}: 1 rank x {a['threads']} threads {a['particle_steps_per_second']:.4e}"
      f" | {b['ranks']} ranks x 1 thread {b['particle_steps_per_second']:.4e}"
      f" (exchange {100 * b['exchange_fraction']:.1f} % of the wall time on the rank that waits most,"
      f" {b['bytes_sent_per_rank_step']:.0f} B sent per rank per step)"
      f" | ratio {b['particle_steps_per_second'] / a['particle_steps_per_second']:.3f} | {same}")
PY
    k=$((k + 1))
  done
done
