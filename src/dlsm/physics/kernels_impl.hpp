// Template definitions of kernels.hpp.
#pragma once

#include "dlsm/core/parallel.hpp"

namespace dlsm {

template <ContinuumLaw Law>
double bond_energy(const Particles& p, const ContinuumBonds& b, const std::vector<Law>& laws) {
  return deterministic_sum(b.size(), [&](std::size_t e) { return laws[b.law[e]].energy(kinematics(p, b, e), b.state[e]); });
}

template <ContinuumLaw Law>
std::vector<Sym3> particle_stress(const Particles& p, const ContinuumBonds& b, const std::vector<Law>& laws) {
  std::vector<Mat3> acc(p.x0.size(), Mat3::Zero());
  for_each_bond_by_color(b, [&](std::size_t e) {
    const auto i = static_cast<std::size_t>(b.i[e]);
    const auto j = static_cast<std::size_t>(b.j[e]);
    const auto k = kinematics(p, b, e);
    const Vec3 f = laws[b.law[e]].respond(k, b.state[e]).force;  // on i from j
    const Mat3 fx = f * (k.n * k.l).transpose();
    acc[i] += fx;  // on j: (-f) (x) (-(dx)) is the same tensor
    acc[j] += fx;
  });
  std::vector<Sym3> s(p.x0.size());
#pragma omp parallel for schedule(static) if (s.size() > kParallelMin)
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = Sym3::from(acc[i] / (2.0 * p.volume[i]));
  return s;
}

}  // namespace dlsm
