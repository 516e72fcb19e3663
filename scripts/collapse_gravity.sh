#!/usr/bin/env bash
# Brackets the gravity at which the jointed slope of paper 3.5 collapses (examples/jointed_slope/collapse.toml):
# for a held gravity G the case's protocol is run with G in place of 400 g (the paper's ramp, 20 g per ms with
# local damping 0.8, up to G; G held for HOLD seconds with local damping 0.1), and the slope has collapsed
# when its crest point A has dropped by more than a tenth of the slope's height (33 mm, the criterion of
# tests/slow/jointed_slope_collapse_test.cpp) while G is held. Bisection between LO (holds) and HI
# (collapses) until HI - LO <= TOL g. Figures: docs/VERIFICATION.md, "3.5 past failure".
#
#   scripts/collapse_gravity.sh [LO HI TOL] [-- extra dlsm --set overrides]
#   COARSE=1 (default): d = 10 mm, a 20 mm slab (the CI test's model); COARSE=0: the case as written.
#   HOLD (default 0.03 s), DLSM (default build/release/apps/dlsm/dlsm), OUT (default results/collapse_gravity).
set -euo pipefail
cd "$(dirname "$0")/.."
lo=${1:-50}
hi=${2:-400}
tol=${3:-10}
shift $(($# >= 3 ? 3 : $#))
[[ "${1:-}" == "--" ]] && shift
dlsm=${DLSM:-build/release/apps/dlsm/dlsm}
out=${OUT:-results/collapse_gravity}
hold=${HOLD:-0.03}
case_file=examples/jointed_slope/collapse.toml
sets=()
if [[ "${COARSE:-1}" == 1 ]]; then
  sets+=(--set lattice.particle_size=0.01 --set materials.rock.un_star=9e-7 --set joints.0.set.spacing=0.02
    --set 'bodies.0.box.max=[0.65,0.02,0.06]' --set 'bodies.1.box.max=[0.65,0.02,0.39]')
fi
for extra in "$@"; do sets+=(--set "$extra"); done
mkdir -p "$out"
summary="$out/bracket.csv"
echo "gravity_g,collapsed,A_uz_min_m,A_uz_end_m,A_vz_end_m_per_s,seconds" >"$summary"

# Runs the protocol at G (in g) and prints "1" when the slope collapsed, "0" when it held.
run_at() {
  local g=$1 dir="$out/g_$1"
  local ms2 ramp
  ms2=$(awk -v g="$g" 'BEGIN { printf "%.6g", -9.81 * g }')
  ramp=$(awk -v g="$g" 'BEGIN { printf "%.6g", g / 20.0 / 1000.0 }')  # 20 g per ms
  local start=$SECONDS
  # --force: the script's own directories, replaced by a new bracket.
  "$dlsm" run "$case_file" -q --force --threads "${THREADS:-1}" --out "$dir" "${sets[@]}" \
    --set "stages.0.gravity=[0.0,0.0,$ms2]" --set "stages.0.duration=$ramp" \
    --set "stages.0.gravity_ramp.duration=$ramp" --set "stages.1.gravity=[0.0,0.0,$ms2]" \
    --set "stages.1.duration=$hold" --set stages.2.duration=0.0001 --set output.vtk=false \
    --set output.history_every=100 >"$dir.log" 2>&1 || {
    echo "collapse_gravity.sh: the run at $g g failed, see $dir.log" >&2
    exit 1
  }
  # The slope's height from the case (the slope body's box, z from 0.06 to 0.39 m).
  awk -F, -v g="$g" -v s=$((SECONDS - start)) -v ramp="$ramp" -v height=0.33 '
    NR == 1 { for (i = 1; i <= NF; ++i) { if ($i == "A.uz") uz = i; if ($i == "A.vz") vz = i; if ($i == "time") t = i } next }
    { if ($t > ramp && (min == "" || $uz < min)) min = $uz; last_uz = $uz; last_vz = $vz }
    END { c = (min < -0.1 * height) ? 1 : 0
          printf "%s,%d,%.5g,%.5g,%.4g,%d\n", g, c, min, last_uz, last_vz, s
          print c > "/dev/stderr" }' "$dir/history.csv" 2>"$dir.collapsed" >>"$summary"
  cat "$dir.collapsed"
}

[[ $(run_at "$hi") == 1 ]] || { echo "collapse_gravity.sh: no collapse at HI = $hi g" >&2; exit 1; }
[[ $(run_at "$lo") == 0 ]] || { echo "collapse_gravity.sh: collapse already at LO = $lo g" >&2; exit 1; }
while awk -v a="$lo" -v b="$hi" -v t="$tol" 'BEGIN { exit !(b - a > t) }'; do
  mid=$(awk -v a="$lo" -v b="$hi" 'BEGIN { printf "%.4g", 0.5 * (a + b) }')
  if [[ $(run_at "$mid") == 1 ]]; then hi=$mid; else lo=$mid; fi
  echo "collapse_gravity.sh: bracket ($lo, $hi] g" >&2
done
echo "collapse gravity (held $hold s): ($lo, $hi] g; runs in $summary"
