#include "dlsm/model/joint_rotation.hpp"

#include <omp.h>

#include <algorithm>

#include "dlsm/core/parallel.hpp"
#include "dlsm/laws/continuum.hpp"

namespace dlsm {

// Stencil particles per parallel pass below which one thread does it (each carries ~18 bonds of work).
constexpr std::ptrdiff_t kStencilParallelMin = static_cast<std::ptrdiff_t>(kParallelMin / 16);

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
  // Receivers: both ends of each entry, counted then placed in entry order (a stable counting sort).
  std::vector<std::size_t> rslot(count, 0);
  for (std::size_t e : s.bond)
    for (Index end : {b.i[e], b.j[e]}) rslot[static_cast<std::size_t>(end)] = 1;
  for (std::size_t i = 0; i < count; ++i)
    if (rslot[i]) {
      s.receiver.push_back(static_cast<Index>(i));
      rslot[i] = s.receiver.size();
    }
  s.receive_begin.assign(s.receiver.size() + 1, 0);
  for (std::size_t e : s.bond)
    for (Index end : {b.i[e], b.j[e]}) ++s.receive_begin[rslot[static_cast<std::size_t>(end)]];
  for (std::size_t q = 1; q < s.receive_begin.size(); ++q) s.receive_begin[q] += s.receive_begin[q - 1];
  s.receives.resize(s.receive_begin.back());
  std::vector<std::size_t> at(s.receive_begin.begin(), s.receive_begin.end() - 1);
  for (std::size_t r = 0; r < s.bond.size(); ++r) {
    const std::size_t e = s.bond[r];
    s.receives[at[rslot[static_cast<std::size_t>(b.i[e])] - 1]++] = 2 * r;
    s.receives[at[rslot[static_cast<std::size_t>(b.j[e])] - 1]++] = 2 * r + 1;
  }
  return s;
}

void compute_joint_rotations(Particles& p, const ContinuumBonds& b, RotationStencil& s, Index first,
                             Index last) {
  if (s.empty()) return;
  s.active.resize(s.bond.size(), 0);
  p.joint_rotation.resize(p.x0.size(), Vec3::Zero());
  const auto lo = std::lower_bound(s.particle.begin(), s.particle.end(), first) - s.particle.begin();
  const auto hi = std::lower_bound(s.particle.begin(), s.particle.end(), last) - s.particle.begin();
#pragma omp parallel for schedule(static) if (hi - lo > kStencilParallelMin)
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

void add_rotation_reactions(Particles& p, const ContinuumBonds& b, RotationStencil& s, Index first,
                            Index last, std::vector<double>* magnitude) {
  if (s.empty()) return;
  if (omp_get_max_threads() == 1) {
    // One thread: scattered straight from the stencil's order, which is each particle's gather order (the
    // same sums, bitwise; 1.2 times faster than the two passes below on one thread, measured).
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
    return;
  }
  s.reaction.resize(s.bond.size());
  s.acts.assign(s.bond.size(), 0);
  const auto n = static_cast<std::ptrdiff_t>(s.size());
  // Each entry's pair force, per stencil particle as for_each_rotation_reaction computes it.
#pragma omp parallel for schedule(static) if (n > kStencilParallelMin)
  for (std::ptrdiff_t k = 0; k < n; ++k)
    rotation_reactions_of(p, b, s, static_cast<std::size_t>(k), first, last,
                          [&](std::size_t r, std::size_t, const Vec3& h) {
                            s.reaction[r] = h;
                            s.acts[r] = 1;
                          });
  // Gathered per receiving particle, in the serial order: +h on the bond's i, -h on its j.
  const auto nr = static_cast<std::ptrdiff_t>(s.receiver.size());
#pragma omp parallel for schedule(static) if (nr > kStencilParallelMin)
  for (std::ptrdiff_t qq = 0; qq < nr; ++qq) {
    const auto q = static_cast<std::size_t>(qq);
    const auto k = static_cast<std::size_t>(s.receiver[q]);
    for (std::size_t t = s.receive_begin[q]; t < s.receive_begin[q + 1]; ++t) {
      const std::size_t r = s.receives[t] / 2;
      if (!s.acts[r]) continue;
      const Vec3& h = s.reaction[r];
      if (s.receives[t] % 2 == 0)
        p.f[k] += h;
      else
        p.f[k] -= h;
      if (magnitude) (*magnitude)[k] += h.norm();
    }
  }
}

}  // namespace dlsm
