// Large-displacement kinematics (solver.kinematics = "large", issue 15): the bond forces of a configuration
// moved by rotations and displacements of any size. Any rigid motion of the whole model gives zero force,
// and the forces of a rotated configuration are the rotated forces (objectivity).
//
// Per particle (the strain pass, large_strain): the least-squares deformation gradient over its intact
// continuum bonds, F = I + (sum du dx^T) M^-1 (the small path's eps is sym(F) - I), and its polar
// decomposition F = R U; strain holds U - I (rotation-free, in the reference frame), rotation R.
// Per continuum bond i -> j (reference n, l; current bond vector d = l n + u_j - u_i):
//   - the bond's rotation Q is the mean of R_i and R_j (mean_rotation);
//   - the law sees the bond in its co-rotated reference frame: stretch |d| - l, direction n, the mean of the
//     two particles' rotation-free strains (ContinuumKinematics with du = (|d| - l) n);
//   - its force f (on i, reference frame) acts in the current configuration as (f.n) d/|d| (the normal
//     spring along the current bond, with the current length) plus the shear part Q (f - (f.n) n), without
//     its component along d (to_current).
// Per joint bond (co-rotational): Q the mean rotation of the two blocks it joins (each block, the particles
// joined by intact continuum bonds, turned as a body: the best-fit rotation of its particles), the law sees
// du = Q^T (d - (s R_a + (1 - s) R_b) dx) (+ in-situ du0: the jump at the point where the bond crosses the
// joint, a fraction s from i, each side carried by its block) with the reference joint normal n^D (so the
// normal turns with the blocks,
// and the laws' shear histories stay in the co-rotated frame), and its force is Q f. The blocks' rotations,
// not the particles': a particle's own R also holds its elastic rotation (of the order of the strain), and
// that rotation times the bond length is of the order of a stiff joint's whole elastic deformation (a block
// resting on a joint at 50 degrees friction crept 0.27 m in 1 s with the particles' rotations).
// A particle whose neighbourhood is degenerate (M^-1 = 0: no F; a corner cut off by joints, a particle whose
// bonds broke) has zero strain, as in small kinematics, and the mean rotation of its continuum neighbours
// that have one (their block's); with none, its rotation is unknown (a zero quaternion) and its bonds turn
// with their other particle (mean_rotation). One whose F is inverted or not finite (det F <= 0) falls back
// to R = I and U = sym(F), the small strain.
//
// Scalar code, compiled once (not per kernel target: every kernel gives the same results by construction),
// over the same slab partition as the small path (even slabs, then odd): bitwise the same for any thread
// count. The public passes (compute_strain, compute_bond_forces, add_joint_forces, ...) choose this path
// once per pass when Particles::large_kinematics().
#pragma once

#include <omp.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/laws/continuum.hpp"
#include "dlsm/laws/joint.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/model/particles.hpp"
#include "dlsm/model/slab_loop.hpp"

namespace dlsm {

using Quat = Eigen::Quaterniond;

// Polar decomposition F = R U (R proper orthogonal, U symmetric positive definite) by Newton's iteration
// X <- (X + X^-T) / 2 from X = F (Higham 1986), quadratically convergent; stopped when no entry changes by
// more than 1e-15 (relative to the order-1 entries of a rotation), at most 40 iterations. Returns false,
// R and U left unchanged, when det F <= 0 or is not finite.
bool polar_decomposition(const Mat3& F, Mat3& R, Mat3& U);

// The mean of two rotations: the normalised sum of their unit quaternions, signs aligned (q and -q are the
// same rotation): the midpoint of the shortest arc between them. mean_rotation(q, q) = q. A zero quaternion
// is a particle whose rotation is unknown (see large_strain): the mean is then the other one (the identity
// if neither is known).
DLSM_INLINE Quat mean_rotation(const Quat& a, const Quat& b) {
  const Eigen::Vector4d c = a.coeffs().dot(b.coeffs()) >= 0 ? Eigen::Vector4d(a.coeffs() + b.coeffs())
                                                            : Eigen::Vector4d(a.coeffs() - b.coeffs());
  const double n2 = c.squaredNorm();
  if (n2 == 0) return Quat::Identity();
  Quat q;
  q.coeffs() = c / std::sqrt(n2);
  return q;
}

// Switches the particles to large kinematics (sizes gradient and rotation, F = I, R = I; with blocks, also
// block_of and block_rotation, which the joint bonds need) or back to small (clears them).
void set_large_kinematics(Particles& p, bool large, bool blocks = true);

// The strain pass of large kinematics: F, R and U - I of every particle (Particles::gradient, rotation,
// strain).
void large_strain(Particles& p, const ContinuumBonds& b);

// Continuum bond e in large kinematics.
struct LargeContinuumBond {
  ContinuumKinematics k;  // what the law sees: the bond in its co-rotated reference frame
  Vec3 d;                 // current bond vector, i -> j
  Vec3 axis;              // d / |d| (Q n if |d| = 0)
  Quat q;                 // the bond's rotation Q
};

DLSM_INLINE LargeContinuumBond large_kinematics(const Particles& p, const ContinuumBonds& b, std::size_t e) {
  const auto i = static_cast<std::size_t>(b.i[e]);
  const auto j = static_cast<std::size_t>(b.j[e]);
  const auto& g = b.directions[b.dir[e]];
  LargeContinuumBond r;
  r.q = mean_rotation(p.rotation[i], p.rotation[j]);
  r.d = g.n * g.l + (p.u[j] - p.u[i]);
  const double len = r.d.norm();
  r.axis = len > 0 ? Vec3(r.d / len) : Vec3(r.q * g.n);
  double stretch = len - g.l;
  Sym3 strain = mean(p.strain[i], p.strain[j]);
  if (!p.prestrain.empty()) {  // the in-situ pre-strain, in the co-rotated frame as in the small path
    const Sym3 e0 = mean(p.prestrain[i], p.prestrain[j]);
    stretch += (e0 * g.n).dot(g.n) * g.l;
    strain = Sym3{strain.xx + e0.xx, strain.yy + e0.yy, strain.zz + e0.zz,
                  strain.yz + e0.yz, strain.xz + e0.xz, strain.xy + e0.xy};
  }
  r.k = ContinuumKinematics{stretch * g.n, g.n, g.l, strain};
  return r;
}

// The force on i in the current configuration of a law's force f_ref in the bond's co-rotated frame: the
// normal part along the current bond, the shear part rotated by Q and made normal to the current bond.
DLSM_INLINE Vec3 to_current(const LargeContinuumBond& lb, const Vec3& f_ref) {
  const double fn = f_ref.dot(lb.k.n);
  const Vec3 fs = lb.q * Vec3(f_ref - fn * lb.k.n);
  return fn * lb.axis + (fs - fs.dot(lb.axis) * lb.axis);
}

// Joint bond e of a joint group in large kinematics (co-rotational).
struct LargeJointBond {
  JointKinematics k;  // what the law sees: du in the bond's co-rotated frame, the reference normal n^D
  Vec3 d;             // current vector i -> j
  Quat q;             // the bond's rotation Q
};

DLSM_INLINE LargeJointBond large_joint_kinematics(const Particles& p, const JointBonds& g, std::size_t e) {
  const auto i = static_cast<std::size_t>(g.i[e]);
  const auto j = static_cast<std::size_t>(g.j[e]);
  LargeJointBond r;
  const Quat& qa = p.block_rotation[p.block_of[i]];
  const Quat& qb = p.block_rotation[p.block_of[j]];
  r.q = mean_rotation(qa, qb);
  const Vec3 dx = p.x0[j] - p.x0[i];
  r.d = dx + (p.u[j] - p.u[i]);
  // The jump across the joint at the point P where the bond crosses it (a fraction s of the way from i):
  // each block carries its side of P with its own rotation, x_i + R_a (P - X_i) and x_j + R_b (P - X_j), so
  // the jump is d - (s R_a + (1 - s) R_b) dx (zero for any rigid motion of the two blocks together, and for
  // two blocks turning relative to each other about P; an unknown rotation is the other block's).
  const Quat& ra = qa.coeffs().squaredNorm() > 0 ? qa : r.q;
  const Quat& rb = qb.coeffs().squaredNorm() > 0 ? qb : r.q;
  const double s = g.crossing_at(e);
  const Vec3 carried = s * (ra * dx) + (1.0 - s) * (rb * dx);
  r.k = JointKinematics{Vec3(r.q.conjugate() * Vec3(r.d - carried)), g.normal[e], g.area[e]};
  if (!g.du0.empty()) r.k.du += g.du0[e];
  return r;
}

// +f on i, -f on j, and |f| to both ends' force magnitudes when they are collected.
DLSM_INLINE void add_pair_force(Particles& p, std::size_t i, std::size_t j, const Vec3& f,
                                std::vector<double>* magnitude) {
  p.f[i] += f;
  p.f[j] -= f;
  if (magnitude) {
    const double m = f.norm();
    (*magnitude)[i] += m;
    (*magnitude)[j] += m;
  }
}

// A continuum bond that handed its pair over to contact detection (model/contacts.hpp): no force.
DLSM_INLINE bool continuum_released(const ContinuumBonds& b, std::size_t e) {
  return !b.released.empty() && b.released[e] != 0;
}

// A broken continuum bond is released when its particles have moved release_distance apart from their
// bonded relative position (in the bond's co-rotated frame) and are not in compression: its force is then
// zero already, so handing the pair over to contacts (which start at the contact distance <= the bond
// length, with no shear force) makes no jump.
DLSM_INLINE bool releases_now(const ContinuumBonds& b, std::size_t e, const LargeContinuumBond& lb) {
  const auto& g = b.directions[b.dir[e]];
  const double len = lb.d.norm();
  if (len < g.l) return false;
  return (Vec3(lb.q.conjugate() * lb.d) - g.l * g.n).norm() >= b.release_distance;
}

// compute_bond_forces in large kinematics: sets p.f to the sum of continuum bond forces (magnitude, broken
// bonds as there). Bonds released now are counted in b.releases.
template <ContinuumLaw Law>
void large_continuum_forces(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws,
                            std::vector<std::size_t>& newly_broken, std::vector<double>* magnitude) {
  if (magnitude) magnitude->resize(p.x0.size());
  std::vector<std::vector<std::size_t>> broken(static_cast<std::size_t>(omp_get_max_threads()));
  const auto& sl = b.slabs;
  std::size_t released = 0;
#pragma omp parallel if (b.size() > kParallelMin) reduction(+ : released)
  {
    auto& mine = broken[static_cast<std::size_t>(omp_get_thread_num())];
    for (std::size_t parity = 0; parity < 2; ++parity)
      for_slabs_of_parity(sl.count(), parity, [&](std::size_t s) {
        if (s % 2 == 0) {
          zero_even_slab(p.f, sl, s, Vec3(Vec3::Zero()));
          if (magnitude) zero_even_slab(*magnitude, sl, s, 0.0);
        }
        for (std::size_t e = sl.begin[s], e1 = sl.begin[s + 1]; e < e1; ++e) {
          const auto i = static_cast<std::size_t>(b.i[e]);
          const auto j = static_cast<std::size_t>(b.j[e]);
          assert(b.law[e] < laws.size());
          if (continuum_released(b, e)) continue;
          const LargeContinuumBond lb = large_kinematics(p, b, e);
          const BondResponse r = laws[b.law[e]].respond(lb.k, b.state[e]);
          if (r.state != b.state[e]) {
            if (b.state[e] == kIntact) mine.push_back(e);
            b.state[e] = r.state;
          }
          if (b.state[e] != kIntact && b.release_distance > 0 && releases_now(b, e, lb)) {
            b.released[e] = 1;
            ++released;
            continue;
          }
          const Vec3 f = to_current(lb, r.force);
          add_pair_force(p, i, j, f, magnitude);
        }
      });
  }
  for (auto& v : broken) newly_broken.insert(newly_broken.end(), v.begin(), v.end());
  std::sort(newly_broken.begin(), newly_broken.end());
  b.releases += released;
}

// A joint bond that handed its pair over to contact detection: no force.
DLSM_INLINE bool joint_released(const JointBonds& g, std::size_t e) {
  return !g.released.empty() && g.released[e] != 0;
}

template <class State>
struct LargeJointResponse {
  Vec3 force;          // on i, in the current configuration
  State state;         // the law's new history
  std::uint8_t event;  // the law's event
  bool release;        // slid or opened release_distance: to be released now (force zero)
};

// One joint bond in large kinematics: the law's response in the co-rotated frame, turned into the current
// one. With contacts (release_distance > 0) a bond that has slid or opened release_distance is released:
// its particles then touch the other side through facing contacts (model/contacts.hpp), which measure the
// overlap along the joint's normal as the bond did, with the same stiffness per area: the normal force goes
// on without a jump.
template <class Law>
DLSM_INLINE LargeJointResponse<typename Law::State> large_joint_response(const Particles& p,
                                                                         const JointGroup<Law>& g,
                                                                         std::size_t e) {
  const LargeJointBond lb = large_joint_kinematics(p, g, e);
  const auto r = g.laws[g.law[e]].respond(lb.k, g.state[e]);
  LargeJointResponse<typename Law::State> out{lb.q * r.force, r.state, r.event, false};
  const double R = g.release_distance;
  if (R > 0) {
    const double opening = lb.k.du.dot(lb.k.n);
    const double slip = (lb.k.du - opening * lb.k.n).norm();
    if (std::max(slip, opening) >= R) {
      out.release = true;
      out.force = Vec3::Zero();
    }
  }
  return out;
}

// add_joint_forces in large kinematics. Bonds released now are counted in g.releases.
template <class Law>
void large_joint_forces(Particles& p, JointGroup<Law>& g, std::vector<JointEvent>& events,
                        std::vector<double>* magnitude) {
  if (g.size() == 0) return;
  std::vector<std::vector<JointEvent>> found(static_cast<std::size_t>(omp_get_max_threads()));
  const auto& sl = g.slabs;
  std::size_t released = 0;
#pragma omp parallel if (g.size() > kParallelMin) reduction(+ : released)
  {
    auto& mine = found[static_cast<std::size_t>(omp_get_thread_num())];
    for (std::size_t parity = 0; parity < 2; ++parity)
      for_slabs_of_parity(sl.count(), parity, [&](std::size_t s) {
        for (std::size_t e = sl.begin[s], e1 = sl.begin[s + 1]; e < e1; ++e) {
          const auto i = static_cast<std::size_t>(g.i[e]);
          const auto j = static_cast<std::size_t>(g.j[e]);
          assert(g.law[e] < g.laws.size());
          if (joint_released(g, e)) continue;
          const auto r = large_joint_response(p, g, e);
          if (r.event != kJointNoEvent) mine.push_back({e, r.event});
          g.state[e] = r.state;
          if (r.release) {
            g.released[e] = 1;
            ++released;
            continue;
          }
          add_pair_force(p, i, j, r.force, magnitude);
        }
      });
  }
  const std::size_t first = events.size();
  for (auto& v : found) events.insert(events.end(), v.begin(), v.end());
  std::sort(events.begin() + static_cast<std::ptrdiff_t>(first), events.end(),
            [](const JointEvent& a, const JointEvent& b) { return a.bond < b.bond; });
  g.releases += released;
}

}  // namespace dlsm
