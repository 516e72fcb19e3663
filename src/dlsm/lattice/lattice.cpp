#include "dlsm/lattice/lattice.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "dlsm/core/error.hpp"

namespace dlsm {

namespace {

// cubic II: per particle 3 face bonds of length d and 6 edge bonds of length sqrt(2) d -> alpha = 15 d^2 /
// d^3.
LatticeConstants cubic2_constants(double d, double gap) {
  return {15.0 / d, d * d * d, d * d, 0.25 * d, d * (1.0 + gap)};
}
std::vector<Sublattice> cubic2_sublattices(double d) {
  return {{d, 0.5 * d}};
}
double cubic2_weight(double, double) {
  return 1.0;
}

// bcc: nearest neighbours touch (distance d), lattice constant a = 2d/sqrt(3); bcc II bonds the 8 nearest (d,
// along <111>) and the 6 second neighbours (a, along <100>). Two particles per cubic cell, V = a^3 / 2.
//
// Under a uniform strain, bond springs kn1, ks1 on the nearest and kn2, ks2 on the second neighbours give
// (Cauchy-Born, bonds counted once: 4 along <111>, 3 along <100>)
//   C11 = (2/a) ((kn1 + 2 ks1)/3 + kn2),  C12 = (2/a) (kn1 - ks1)/3,  C44 = (2/a) ((kn1 + ks1/2)/3 + ks2/2),
// isotropic (C11 - C12 = 2 C44) only if kn2 - ks2 = (2/3)(kn1 - ks1). One spring pair on all bonds is
// isotropic only for kn = ks (nu = 0); with the second neighbours' springs w = 2/3 of the nearest ones it is
// isotropic for every nu, and then C12 = alpha (kn1 - ks1)/15, C44 = alpha (2 kn1 + 3 ks1)/30 with
// alpha = sum w l^2 / V = (4 d^2 + 3 (2/3) a^2) / (a^3 / 2) = 10 / a: the cubic II formula of Eqs. 26-28.
constexpr double kBccSecondWeight = 2.0 / 3.0;
LatticeConstants bcc_constants(double d, double gap) {
  const double a = 2.0 * d / std::sqrt(3.0);
  const double alpha = (4.0 * d * d + 3.0 * kBccSecondWeight * a * a) / (0.5 * a * a * a);
  return {alpha, 0.5 * a * a * a, a * a, 0.25 * d, d * (1.0 + gap)};
}
std::vector<Sublattice> bcc_sublattices(double d) {
  const double a = 2.0 * d / std::sqrt(3.0);
  return {{a, 0.25 * a}, {a, 0.75 * a}};
}
// Nearest neighbours at d, second at a = 1.155 d: a bond longer than the midpoint is a second neighbour.
double bcc_weight(double l, double d) {
  return l > 0.5 * (1.0 + 2.0 / std::sqrt(3.0)) * d ? kBccSecondWeight : 1.0;
}

}  // namespace

const std::vector<LatticeKind>& lattice_kinds() {
  static const std::vector<LatticeKind> kinds{
      {LatticeType::kCubic2, "cubic2",
       "simple cubic grid of spacing d, bonds to the 6 face and 12 edge neighbours (gap < 0.5 d)",
       cubic2_constants, cubic2_sublattices, cubic2_weight},
      {LatticeType::kBcc, "bcc",
       "body-centred cubic, nearest neighbours at distance d, bonds to the 8 nearest and 6 second neighbours "
       "(their springs 2/3 of the nearest ones': isotropic)",
       bcc_constants, bcc_sublattices, bcc_weight}};
  return kinds;
}

const LatticeKind& lattice_kind(LatticeType t) {
  const auto& kinds = lattice_kinds();
  const auto k = static_cast<std::size_t>(t);
  DLSM_CHECK(k < kinds.size() && kinds[k].type == t, "lattice type without an entry in lattice_kinds()");
  return kinds[k];
}

LatticeConstants lattice_constants(const LatticeSpec& s) {
  return lattice_kind(s.type).constants(s.d, s.gap_threshold);
}

double spring_weight(const LatticeSpec& s, double l) {
  return lattice_kind(s.type).spring_weight(l, s.d);
}

std::string to_string(LatticeType t) {
  return std::string(lattice_kind(t).name);
}

bool BodyShape::contains(const Vec3& x, double tol) const {
  for (int c = 0; c < 3; ++c)
    if (x[c] < lo[c] - tol || x[c] > hi[c] + tol) return false;
  for (const auto& h : cuts)
    if ((x - h.point).dot(h.normal) > tol) return false;
  return true;
}

namespace {

// Closed index intervals [first, last] along one axis.
using Intervals = std::vector<std::pair<long, long>>;

Intervals merged(Intervals v) {
  std::sort(v.begin(), v.end());
  Intervals out;
  for (const auto& r : v)
    if (!out.empty() && r.first <= out.back().second + 1)
      out.back().second = std::max(out.back().second, r.second);
    else
      out.push_back(r);
  return out;
}

struct Box {
  Vec3 lo, hi;
};

}  // namespace

// The points of every box are visited in lattice order (z layers, then y rows, then x) over the union of the
// boxes, never over their bounding box: the work and memory scale with the points, however far apart the
// boxes lie. Each axis's index range of a box has one index of slack on each side; the exact test is the
// coordinate against the box with a tolerance of 1e-9 spacings.
std::vector<Vec3> lattice_points(const LatticeSpec& spec, const Vec3& origin,
                                 const std::vector<std::pair<Vec3, Vec3>>& box_list) {
  const auto sublattices = lattice_kind(spec.type).sublattices(spec.d);  // same spacing on every axis
  const double sp = sublattices[0].spacing, off0 = sublattices[0].offset, tol = 1e-9 * sp;
  std::vector<Box> boxes;
  for (const auto& [lo, hi] : box_list) boxes.push_back({lo, hi});
  auto range = [&](const Box& b, int c) -> std::pair<long, long> {
    return {static_cast<long>(std::ceil((b.lo[c] - origin[c] - off0) / sp - 1e-9)) - 1,
            static_cast<long>(std::floor((b.hi[c] - origin[c] - off0) / sp + 1e-9)) + 1};
  };
  auto inside = [&](const Box& b, int c, double x) { return x >= b.lo[c] - tol && x <= b.hi[c] + tol; };
  double est = 0;
  Intervals zs;
  for (const auto& b : boxes) {
    zs.push_back(range(b, 2));
    double n = double(sublattices.size());
    for (int c = 0; c < 3; ++c) n *= double(range(b, c).second - range(b, c).first + 1);
    est += n;
  }
  std::vector<Vec3> pts;
  if (est > 0 && est < 1e12) pts.reserve(static_cast<std::size_t>(est));
  std::vector<const Box*> at_z, at_y;
  for (const auto& [k0, k1] : merged(zs))
    for (long k = k0; k <= k1; ++k)
      // Interleave sublattices layer by layer in z so neighbours stay close in memory.
      for (const auto& [spacing, off] : sublattices) {
        const double z = origin.z() + off + double(k) * spacing;
        at_z.clear();
        Intervals ys;
        for (const auto& b : boxes)
          if (inside(b, 2, z)) {
            at_z.push_back(&b);
            ys.push_back(range(b, 1));
          }
        for (const auto& [j0, j1] : merged(ys))
          for (long j = j0; j <= j1; ++j) {
            const double y = origin.y() + off + double(j) * spacing;
            Intervals xs;
            for (const Box* b : at_z)
              if (inside(*b, 1, y)) xs.push_back(range(*b, 0));
            for (const auto& [i0, i1] : merged(xs))
              for (long i = i0; i <= i1; ++i) {
                const double x = origin.x() + off + double(i) * spacing;
                for (const Box* b : at_z)
                  if (inside(*b, 1, y) && inside(*b, 0, x)) {
                    pts.emplace_back(x, y, z);
                    break;
                  }
              }
          }
      }
  return pts;
}

}  // namespace dlsm
