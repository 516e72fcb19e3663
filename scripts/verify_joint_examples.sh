#!/usr/bin/env bash
# Runs the paper's joint examples 3.1 (jointed block) and 3.2 (sliding block) with the parameter values of the
# paper, writes the results to results/verify/ and the plots to docs/img/ (scripts/plot_examples.py).
#
#   scripts/verify_joint_examples.sh [--threads N] [--reuse] [--no-fine] [--dlsm PATH] [--img DIR]
#
#   --threads N  threads per run (default 2)
#   --reuse      skip a run whose result directory already holds a summary.json with status "completed"
#   --no-fine    3.1 at d = 1 and 0.5 m only (the d = 0.25 m runs take ~20 s each on 2 threads, release build)
#   --dlsm PATH  the program (default build/ci/apps/dlsm/dlsm; build it with cmake --build --preset ci)
#   --img DIR    where the PNGs go (default docs/img)
#
# Outputs: results/verify/sliding_block/phi{10,20,30,50}/, results/verify/jointed_block/d{D}_kn{K}/,
# results/verify/jointed_block/errors.csv (d, kn, u, Eq. 44, error, steps, wall time), and
# DIR/sliding_block.png, DIR/jointed_block.png, DIR/jointed_block_error.png.
set -euo pipefail
cd "$(dirname "$0")/.."

threads=2
reuse=0
fine=1
dlsm=build/ci/apps/dlsm/dlsm
img=docs/img
while [[ $# -gt 0 ]]; do
  case "$1" in
    --threads) threads="$2"; shift 2 ;;
    --reuse) reuse=1; shift ;;
    --no-fine) fine=0; shift ;;
    --dlsm) dlsm="$2"; shift 2 ;;
    --img) img="$2"; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "verify_joint_examples.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ ! -x "$dlsm" ]]; then
  echo "verify_joint_examples.sh: '$dlsm' not found; build with: cmake --preset ci && cmake --build --preset ci" >&2
  exit 2
fi
python=/usr/bin/python3  # has numpy and matplotlib
# Idle OpenMP threads sleep instead of spinning: on a busy machine spinning threads make a 2-thread run up to
# 20 times slower (measured: 500 steps of 3.1 at d = 0.5 m, 79 s spinning, 4.5 s passive).
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
out=results/verify

run() {  # run DIR ARGS...: dlsm run ARGS into DIR
  local dir="$1"; shift
  if [[ $reuse -eq 1 && -f "$dir/summary.json" ]] && grep -q '"status": "completed"' "$dir/summary.json"; then
    echo "reuse $dir"
    return
  fi
  rm -rf "$dir"
  echo "run   $dir"
  "$dlsm" run "$@" --out "$dir" -q --threads "$threads" > /dev/null
}

# 3.2 sliding block: phi = 10, 20, 30 deg slide; phi = 50 deg > 45 deg stays at rest. The block settles with
# friction 89 deg before the release, except in the stable case, which settles with its own friction (see the
# case file for why).
sliding_dirs=()
for phi in 10 20 30 50; do
  settle=89
  [[ $phi -ge 45 ]] && settle=$phi
  dir=$out/sliding_block/phi$phi
  run "$dir" examples/sliding_block/sliding_block.toml \
    --set "stages.0.joints.base.friction=$settle" --set "stages.1.joints.base.friction=$phi"
  sliding_dirs+=("$dir")
done

# 3.1 jointed block: kn^J = ks^J = 10, 50, 100, 1000 MPa/m at d = 1, 0.5 and 0.25 m.
sizes=(1.0 0.5)
[[ $fine -eq 1 ]] && sizes+=(0.25)
jointed_dirs=()
for d in "${sizes[@]}"; do
  for kn in 10 50 100 1000; do
    dir=$out/jointed_block/d${d}_kn${kn}
    run "$dir" examples/jointed_block/jointed_block.toml --set "lattice.particle_size=$d" \
      --set "joints.0.kn=${kn}e6" --set "joints.0.ks=${kn}e6" --set output.vtk=false
    jointed_dirs+=("$dir")
  done
done

"$python" scripts/plot_examples.py --out "$img" \
  --sliding "${sliding_dirs[@]}" \
  --jointed "${jointed_dirs[@]}" --write-table "$out/jointed_block/errors.csv"
