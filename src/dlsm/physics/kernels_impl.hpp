// Template definitions of kernels.hpp.
#pragma once

#include "dlsm/core/parallel.hpp"

namespace dlsm {

template <ContinuumLaw Law>
double bond_energy(const Particles& p, const ContinuumBonds& b, const std::vector<Law>& laws) {
  return deterministic_sum(
      b.size(), [&](std::size_t e) { return laws[b.law[e]].energy(kinematics(p, b, e), b.state[e]); });
}

template <ContinuumLaw Law>
std::vector<Mat3> continuum_virial(const Particles& p, const ContinuumBonds& b,
                                   const std::vector<Law>& laws) {
  std::vector<Mat3> acc(p.x0.size(), Mat3::Zero());
  for_each_bond_by_slab(b, [&](std::size_t e) {
    const auto i = static_cast<std::size_t>(b.i[e]);
    const auto j = static_cast<std::size_t>(b.j[e]);
    const auto k = kinematics(p, b, e);
    const Vec3 f = laws[b.law[e]].respond(k, b.state[e]).force;  // on i from j
    const Mat3 fx = f * (k.n * k.l).transpose();
    acc[i] += fx;  // on j: (-f) (x) (-(dx)) is the same tensor
    acc[j] += fx;
  });
  return acc;
}

}  // namespace dlsm
