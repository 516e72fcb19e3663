#include "dlsm/model/surface.hpp"

#include <fmt/format.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <map>

#include "dlsm/core/error.hpp"
#include "dlsm/laws/stiffness.hpp"
#include "dlsm/model/model.hpp"

namespace dlsm {

namespace {

// The lattice's bond vectors (both signs), each with its index, from the model's bonds; at most 64 so that a
// particle's present bonds are one bit mask.
struct Directions {
  std::vector<Vec3> offset;  // x_j - x_i in the reference configuration
  std::vector<int> opposite;
  std::map<std::array<long long, 3>, int> index;
  double d = 1;

  std::array<long long, 3> key(const Vec3& v) const {
    return {std::llround(v.x() / d * 1e6), std::llround(v.y() / d * 1e6), std::llround(v.z() / d * 1e6)};
  }
  int find(const Vec3& v) const {
    const auto it = index.find(key(v));
    return it == index.end() ? -1 : it->second;
  }
  int add(const Vec3& v) {
    if (const int k = find(v); k >= 0) return k;
    for (const Vec3& w : {v, Vec3(-v)}) {
      index.emplace(key(w), static_cast<int>(offset.size()));
      offset.push_back(w);
    }
    const int k = static_cast<int>(offset.size()) - 2;
    opposite.push_back(k + 1);
    opposite.push_back(k);
    DLSM_CHECK(offset.size() <= 64, "surface correction: more than 64 bond directions");
    return k;
  }
};

// A particle's present bonds (bit k: direction k) from its continuum and joint bonds.
std::vector<std::uint64_t> present_bonds(const Model& m, Directions& dirs) {
  const auto& x0 = m.particles.x0;
  std::vector<std::uint64_t> present(x0.size(), 0);
  auto add = [&](Index i, Index j) {
    const int k = dirs.add(x0[static_cast<std::size_t>(j)] - x0[static_cast<std::size_t>(i)]);
    present[static_cast<std::size_t>(i)] |= std::uint64_t{1} << k;
    present[static_cast<std::size_t>(j)] |= std::uint64_t{1} << dirs.opposite[static_cast<std::size_t>(k)];
  };
  for (std::size_t e = 0; e < m.bonds.size(); ++e) add(m.bonds.i[e], m.bonds.j[e]);
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.i.size(); ++e) add(g.i[e], g.j[e]);
  });
  return present;
}

// Force of a bond of direction offset v (weight w on kn, ks) under the uniform strain eps.
Vec3 bond_force(const Vec3& v, double w, const SpringStiffness& k, const Mat3& eps) {
  const Vec3 du = eps * v;
  const double l = v.norm();
  const Vec3 n = v / l;
  const double un = du.dot(n);
  return w * (k.kn * un * n + k.ks * (du - un * n));
}

constexpr double kTiny = 1e-9;

}  // namespace

std::vector<SurfaceFactor> surface_factors(const Model& m) {
  Directions dirs;
  dirs.d = m.lattice.d;
  const auto present = present_bonds(m, dirs);
  const std::size_t nd = dirs.offset.size();
  std::vector<Vec3> unit(nd);
  std::vector<double> weight(nd);
  std::vector<long long> length(nd);  // length class: l / d on a 1e-6 grid
  for (std::size_t k = 0; k < nd; ++k) {
    unit[k] = dirs.offset[k].normalized();
    weight[k] = spring_weight(m.lattice, dirs.offset[k].norm());
    length[k] = std::llround(dirs.offset[k].norm() / m.lattice.d * 1e6);
  }
  // The direction along each axis (both sides): a particle that misses it is on a free face normal to it.
  std::array<std::array<int, 2>, 3> axis{};
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s) {
      axis[a][s] = -1;
      for (std::size_t k = 0; k < nd; ++k)
        if ((s == 0 ? unit[k][a] : -unit[k][a]) > 1 - kTiny) axis[a][s] = static_cast<int>(k);
    }

  // Per particle: the added kn and ks (in units of kn) of each of its in-face directions. Few distinct
  // patterns of present bonds and material: cached.
  struct Added {
    std::uint64_t in_face = 0;   // bit k: direction k lies in every free face and is corrected
    std::vector<double> dn, ds;  // per direction
  };
  const auto& p = m.particles;
  const std::size_t np = p.x0.size();
  std::map<std::pair<std::uint64_t, int>, Added> cache;
  std::vector<const Added*> added(np, nullptr);
  for (std::size_t i = 0; i < np; ++i) {
    const int material = m.bodies[p.body[i]].material;
    const auto key = std::make_pair(present[i], material);
    auto it = cache.find(key);
    if (it == cache.end()) {
      it = cache.emplace(key, Added{}).first;
      Added& out = it->second;
      std::array<bool, 3> free_axis{};
      std::vector<int> in_plane;
      for (int a = 0; a < 3; ++a) {
        for (int s = 0; s < 2; ++s)
          if (axis[a][s] >= 0 && !(present[i] >> axis[a][s] & 1)) free_axis[a] = true;
        if (!free_axis[a]) in_plane.push_back(a);
      }
      if (in_plane.size() == 1 || in_plane.size() == 2) {
        std::uint64_t face = 0;
        for (std::size_t k = 0; k < nd; ++k) {
          bool lies = present[i] >> k & 1;
          for (int a = 0; a < 3; ++a)
            if (free_axis[a] && std::abs(unit[k][a]) > kTiny) lies = false;
          if (lies) face |= std::uint64_t{1} << k;
        }
        const auto& mat = m.materials[static_cast<std::size_t>(material)];
        const SpringStiffness k0 = spring_stiffness(mat.E, mat.nu, m.constants.alpha);
        // Uniaxial stress along each in-plane axis t (the other normal strains -nu, no shear): the in-face
        // bonds that cross a plane normal to t carry, h_t times, what they carry in the bulk, where h_t makes
        // up for the missing bonds that cross it: the face layer then carries the bulk's load. h: the mean
        // over the in-plane axes (equal on a lattice face by the lattice's symmetry).
        double sum = 0;
        int count = 0;
        for (const int t : in_plane) {
          Mat3 eps = -mat.nu * Mat3::Identity();
          eps(t, t) = 1.0;
          double missing = 0, carried = 0;
          for (std::size_t k = 0; k < nd; ++k) {
            if (unit[k][t] <= kTiny) continue;
            const double f = bond_force(dirs.offset[k], weight[k], k0, eps)[t];
            if (!(present[i] >> k & 1))
              missing += f;
            else if (face >> k & 1)
              carried += f;
          }
          if (carried > 0 && missing > 0) {
            sum += missing / carried;
            ++count;
          }
        }
        const double h1 = count > 0 ? sum / count : 0.0;  // h - 1
        const bool usable = h1 > 0 && std::isfinite(h1);
        out.dn.assign(nd, 0.0);
        out.ds.assign(nd, 0.0);
        for (std::size_t k = 0; k < nd; ++k)
          if (face >> k & 1) {
            out.dn[k] = h1;                  // kn' = h kn
            out.ds[k] = h1 * k0.ks / k0.kn;  // ks' = h ks = ks + (h - 1) (ks / kn) kn
          }
        if (usable) out.in_face = face;
      }
    }
    if (it->second.in_face != 0) added[i] = &it->second;
  }

  std::vector<SurfaceFactor> factor(m.bonds.size());
  const auto& x0 = p.x0;
  auto grid = [](double v) { return std::round(v * kSurfaceFactorGrid) / kSurfaceFactorGrid; };
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    const auto i = static_cast<std::size_t>(m.bonds.i[e]), j = static_cast<std::size_t>(m.bonds.j[e]);
    if (!added[i] && !added[j]) continue;
    const int k = dirs.find(x0[j] - x0[i]);
    DLSM_CHECK(k >= 0, "surface correction: bond direction not found");
    const auto kj = static_cast<std::size_t>(dirs.opposite[static_cast<std::size_t>(k)]);
    double dn = 0, ds = 0;
    if (added[i] && (added[i]->in_face >> k & 1)) {
      dn += added[i]->dn[static_cast<std::size_t>(k)];
      ds += added[i]->ds[static_cast<std::size_t>(k)];
    }
    if (added[j] && (added[j]->in_face >> kj & 1)) {
      dn += added[j]->dn[kj];
      ds += added[j]->ds[kj];
    }
    factor[e] = {grid(1.0 + 0.5 * dn), grid(0.5 * ds)};
  }
  return factor;
}

void apply_surface_correction(Model& m) {
  const auto factor = surface_factors(m);
  std::map<LawPair, std::uint8_t> law_of;
  for (std::size_t k = 0; k < m.law_pairs.size(); ++k)
    law_of.emplace(m.law_pairs[k], static_cast<std::uint8_t>(k));
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    if (factor[e].kn == 1.0 && factor[e].ks == 0.0) continue;
    LawPair key = m.law_pairs[m.bonds.law[e]];
    key.kn_factor = factor[e].kn;
    key.ks_added = factor[e].ks;
    m.bonds.law[e] = law_pair_index(m.law_pairs, law_of, key, [](std::size_t count) {
      return fmt::format(
          "lattice.surface_correction = true: the corrected face bonds need more than 254 continuum laws "
          "(pairs of materials times distinct surface factors; {} so far); expected at most 254 (use fewer "
          "materials, or lattice.surface_correction = false)",
          count);
    });
  }
}

}  // namespace dlsm
