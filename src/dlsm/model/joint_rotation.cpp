#include "dlsm/model/joint_rotation.hpp"

#include <algorithm>

#include "dlsm/core/parallel.hpp"
#include "dlsm/laws/continuum.hpp"

namespace dlsm {

RotationStencil rotation_stencil(Index n, const ContinuumBonds& b, const JointGroups& groups) {
  const auto count = static_cast<std::size_t>(n);
  std::vector<std::uint8_t> joined(count, 0);
  for_each_group(groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      joined[static_cast<std::size_t>(g.i[e])] = 1;
      joined[static_cast<std::size_t>(g.j[e])] = 1;
    }
  });
  RotationStencil s;
  std::vector<std::size_t> slot(count, 0);  // the particle's place in the stencil, + 1 (0: not in it)
  for (std::size_t i = 0; i < count; ++i)
    if (joined[i]) {
      s.particle.push_back(static_cast<Index>(i));
      slot[i] = s.particle.size();
    }
  s.begin.assign(s.particle.size() + 1, 0);
  for (std::size_t e = 0; e < b.size(); ++e)
    for (Index end : {b.i[e], b.j[e]})
      if (const std::size_t k = slot[static_cast<std::size_t>(end)]) ++s.begin[k];
  for (std::size_t k = 1; k < s.begin.size(); ++k) s.begin[k] += s.begin[k - 1];
  s.bond.resize(s.begin.back());
  std::vector<std::size_t> next(s.begin.begin(), s.begin.end() - 1);
  for (std::size_t e = 0; e < b.size(); ++e)  // increasing e: each list sorted
    for (Index end : {b.i[e], b.j[e]})
      if (const std::size_t k = slot[static_cast<std::size_t>(end)]) s.bond[next[k - 1]++] = e;
  return s;
}

void compute_joint_rotations(Particles& p, const ContinuumBonds& b, RotationStencil& s, Index first,
                             Index last) {
  if (s.empty()) return;
  s.active.resize(s.bond.size(), 0);
  p.joint_rotation.resize(p.x0.size(), Vec3::Zero());
  const auto lo = std::lower_bound(s.particle.begin(), s.particle.end(), first) - s.particle.begin();
  const auto hi = std::lower_bound(s.particle.begin(), s.particle.end(), last) - s.particle.begin();
#pragma omp parallel for schedule(static) if (hi - lo > static_cast <std::ptrdiff_t>(kParallelMin / 16))
  for (std::ptrdiff_t k = lo; k < hi; ++k) {
    const auto i = static_cast<std::size_t>(s.particle[static_cast<std::size_t>(k)]);
    // G = sum du dx^T: the same for either end of a bond (du and dx both change sign).
    Mat3 G = Mat3::Zero();
    for (std::size_t r = s.begin[static_cast<std::size_t>(k)]; r < s.begin[static_cast<std::size_t>(k) + 1];
         ++r) {
      const std::size_t e = s.bond[r];
      s.active[r] = b.state[e] == kIntact ? 1 : 0;
      if (!s.active[r]) continue;
      const auto& g = b.directions[b.dir[e]];
      const Vec3 du = p.u[static_cast<std::size_t>(b.j[e])] - p.u[static_cast<std::size_t>(b.i[e])];
      G.noalias() += du * (g.l * g.n).transpose();
    }
    const Mat3 H = G * p.moment_inv[i].matrix();
    p.joint_rotation[i] = 0.5 * Vec3(H(2, 1) - H(1, 2), H(0, 2) - H(2, 0), H(1, 0) - H(0, 1));
  }
}

void clear_joint_couples(Particles& p, const RotationStencil& s) {
  if (s.empty()) return;
  p.joint_couple.resize(p.x0.size(), Vec3::Zero());
  for (Index i : s.particle) p.joint_couple[static_cast<std::size_t>(i)].setZero();
}

void add_rotation_reactions(Particles& p, const ContinuumBonds& b, const RotationStencil& s, Index first,
                            Index last, std::vector<double>* magnitude) {
  if (s.empty()) return;
  for_each_rotation_reaction(p, b, s, first, last, [&](std::size_t e, const Vec3& h) {
    const auto i = static_cast<std::size_t>(b.i[e]);
    const auto j = static_cast<std::size_t>(b.j[e]);
    p.f[i] += h;
    p.f[j] -= h;
    if (magnitude) {
      const double m = h.norm();
      (*magnitude)[i] += m;
      (*magnitude)[j] += m;
    }
  });
}

}  // namespace dlsm
