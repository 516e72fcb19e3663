// The local rotation that joint bonds take out of their relative displacement in small kinematics
// (solver.joint_rotation = "removed"; the default, "kept", is the paper's whole relative displacement).
//
// Why: the paper's joint spring acts on the whole relative displacement u_j - u_i (Eq. 29), so a rigid
// rotation W of the rock around a joint loads it by W (x_j - x_i) although nothing slides. In a free body the
// blocks between joints then turn against each other until the joint bonds' shear springs are partly
// relieved, and the joint is softer in shear than its ks by a factor that does not depend on the particle
// size (cubic II, an inclined set: 0.58 ks; docs/VERIFICATION.md "Rock mass"). Continuum bonds see no such
// rotation (the strain is sym(grad u)). So each joint bond removes the rotation of the rock on either side of
// the point where it crosses the joint: du - (s w_i + (1 - s) w_j) x (x_j - x_i), s the crossing fraction
// from i, w the small rotation vector (half the curl) of each particle's least-squares displacement gradient
// over its intact continuum bonds, the same cluster as its strain. A rigid motion then loads no joint bond,
// and the jump is the linearised form of what the large kinematics takes out with its blocks' rotations
// (kernels/large.hpp).
//
// The forces stay the gradient of one energy (so the stiffness is symmetric, a free body gains no spin, and
// the explicit scheme stays stable): w_i depends on the displacements of i's cluster, so each joint bond's
// force F also acts on that cluster. With C_i = dE/dw_i = sum over i's joint bonds of (s or 1 - s) F x dx
// (the couple the joint bonds exert on i's rotation, Particles::joint_couple) and w_i = 1/2 sum_b w_b x du_b
// (w_b = M_i^-1 dx_b), each continuum bond b of i carries the pair force h = 1/2 C_i x (M_i^-1 (x_j - x_i)):
// +h on its i, -h on its j (for_each_rotation_reaction).
#pragma once

#include <cstddef>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/model/particles.hpp"

namespace dlsm {

// The particles that joint bonds join and, for each, its continuum bonds: bond[begin[k] .. begin[k + 1])
// are those of particle[k], in increasing bond order (the summation order of its rotation, fixed).
struct RotationStencil {
  std::vector<Index> particle;  // increasing
  std::vector<std::size_t> begin;
  std::vector<std::size_t> bond;
  // Per entry of bond: 1 if it was in its particle's cluster (intact) when compute_joint_rotations last ran,
  // so that the reactions use the cluster the rotation came from even if the bond broke since.
  std::vector<std::uint8_t> active;
  // The particles the reactions act on (both ends of every stencil bond), increasing, and for each its
  // entries of bond in the serial order of the reactions (stencil particle, then bond), as 2 r + (1 if it is
  // the bond's j): receives[receive_begin[q] .. receive_begin[q + 1]) for receiver[q]. The reactions are
  // gathered per receiving particle in that order, so a parallel pass adds them as a serial one would.
  std::vector<Index> receiver;
  std::vector<std::size_t> receive_begin;
  std::vector<std::size_t> receives;
  // Per step scratch: each entry's pair force, and whether it acts (its particle in range, in its cluster).
  std::vector<Vec3> reaction;
  std::vector<std::uint8_t> acts;
  bool empty() const { return particle.empty(); }
  std::size_t size() const { return particle.size(); }
};

RotationStencil rotation_stencil(Index n, const ContinuumBonds& b, const JointGroups& groups);

// Sets p.joint_rotation[i] (sized to the particles) for the stencil's particles i in [first, last) from the
// current displacements: w = axial(skew(G M^-1)), G = sum over intact continuum bonds of du dx^T. Zero for
// a degenerate cluster (M^-1 = 0); nothing for an empty stencil. Parallel over particles, each summed in its
// stencil order: the same on any thread count.
void compute_joint_rotations(Particles& p, const ContinuumBonds& b, RotationStencil& s, Index first,
                             Index last);

// Adds joint bond e's share of the couples on its particles' rotations, dE/dw_i = s F x dx and
// dE/dw_j = (1 - s) F x dx (F its force on i, dx = x_j - x_i, s where the joint crosses it), to
// p.joint_couple.
DLSM_INLINE void add_joint_couple(Particles& p, const JointBonds& g, std::size_t e, const Vec3& force) {
  const auto i = static_cast<std::size_t>(g.i[e]);
  const auto j = static_cast<std::size_t>(g.j[e]);
  const double s = g.crossing_at(e);
  const Vec3 m = force.cross(p.x0[j] - p.x0[i]);
  p.joint_couple[i] += s * m;
  p.joint_couple[j] += (1.0 - s) * m;
}

// Zeroes p.joint_couple for the stencil's particles (sizing it to the particles); the joint force sweep then
// adds to it.
void clear_joint_couples(Particles& p, const RotationStencil& s);

// Calls f(entry, bond, h) for each pair force h (+h on the bond's i, -h on its j) that the couple of stencil
// particle k puts on its continuum bonds (entries bond[begin[k] .. begin[k + 1]) of the last
// compute_joint_rotations' cluster), if k's particle is in [first, last).
template <class F>
void rotation_reactions_of(const Particles& p, const ContinuumBonds& b, const RotationStencil& s,
                           std::size_t k, Index first, Index last, F&& f) {
  const Index i = s.particle[k];
  if (i < first || i >= last) return;
  const Vec3& c = p.joint_couple[static_cast<std::size_t>(i)];
  if (c.isZero(0.0)) return;
  const Mat3 mi = p.moment_inv[static_cast<std::size_t>(i)].matrix();
  for (std::size_t r = s.begin[k]; r < s.begin[k + 1]; ++r) {
    if (!s.active[r]) continue;  // not in the cluster w_i came from
    const std::size_t e = s.bond[r];
    const auto& g = b.directions[b.dir[e]];
    f(r, e, Vec3(0.5 * c.cross(mi * (g.l * g.n))));
  }
}

// Calls f(bond, h) for every pair force of the couples of the stencil's particles in [first, last), in the
// stencil's order (a fixed summation order).
template <class F>
void for_each_rotation_reaction(const Particles& p, const ContinuumBonds& b, const RotationStencil& s,
                                Index first, Index last, F&& f) {
  for (std::size_t k = 0; k < s.size(); ++k)
    rotation_reactions_of(p, b, s, k, first, last,
                          [&](std::size_t, std::size_t e, const Vec3& h) { f(e, h); });
}

// Adds the reactions of the couples (for_each_rotation_reaction) to p.f (and their magnitudes), each
// particle's in the stencil's order: parallel, the same on any thread count.
void add_rotation_reactions(Particles& p, const ContinuumBonds& b, RotationStencil& s, Index first,
                            Index last, std::vector<double>* magnitude);

}  // namespace dlsm
