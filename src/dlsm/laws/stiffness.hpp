// Spring stiffness from E and nu (Eqs. 26-28 with the convention of docs/CONVENTIONS.md: alpha = sum w l^2 /
// V with each bond counted once and weighted by its lattice's spring weight w, per-bond energy 1/2 kn un^2 +
// 1/2 ks |us|^2).
#pragma once

namespace dlsm {

struct SpringStiffness {
  double kn;
  double ks;
};

// Both springs scaled by w (a lattice's weight of a bond family, LatticeKind::spring_weight).
inline SpringStiffness operator*(double w, const SpringStiffness& k) {
  return {w * k.kn, w * k.ks};
}

// kn = 3E / (alpha (1 - 2 nu)),  ks = 3 (1 - 4 nu) E / (alpha (1 + nu)(1 - 2 nu)).
inline SpringStiffness spring_stiffness(double E, double nu, double alpha) {
  return {3.0 * E / (alpha * (1.0 - 2.0 * nu)),
          3.0 * (1.0 - 4.0 * nu) * E / (alpha * (1.0 + nu) * (1.0 - 2.0 * nu))};
}

// Two halves of a bond joining different materials act in series.
inline double series(double a, double b) {
  return (a + b) == 0.0 ? 0.0 : 2.0 * a * b / (a + b);
}

}  // namespace dlsm
