// Helpers shared by the engine tests.
#pragma once

#include "dlsm/model/model.hpp"

namespace dlsm::testing {

inline Model make_block(Vec3 size, double d, double E, double nu, double density = 2450.0,
                        LatticeType type = LatticeType::kCubic2) {
  LatticeSpec lat;
  lat.type = type;
  lat.d = d;
  Material m;
  m.name = "rock";
  m.E = E;
  m.nu = nu;
  m.density = density;
  Body b;
  b.name = "block";
  b.shape.lo = Vec3::Zero();
  b.shape.hi = size;
  b.material = 0;
  return build_model(lat, {m}, {b});
}

// Number of continuum bonds of every particle.
inline std::vector<int> bond_counts(const Model& m) {
  std::vector<int> c(m.particles.x0.size(), 0);
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    ++c[static_cast<std::size_t>(m.bonds.i[e])];
    ++c[static_cast<std::size_t>(m.bonds.j[e])];
  }
  return c;
}

}  // namespace dlsm::testing
