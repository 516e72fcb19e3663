// Joint bond forces (Eqs. 9-11 with the joint's law): one sweep over the slab-partitioned bonds of one joint
// group (see model/joint_bonds.hpp), generic over the group's law. The law's code is inlined; a model with
// several joint laws runs this loop once per group, in JointLaws order. The sweep is compiled once per target
// (kernels/joint_forces-inl.hpp) and called through the kernel table (kernels/dispatch.hpp).
#pragma once

#include <vector>

#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/kernels/large.hpp"
#include "dlsm/laws/joint.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/model/particles.hpp"
#include "dlsm/model/slab_loop.hpp"

namespace dlsm {

DLSM_INLINE JointKinematics joint_kinematics(const Particles& p, const JointBonds& g, std::size_t e) {
  JointKinematics k{p.u[static_cast<std::size_t>(g.j[e])] - p.u[static_cast<std::size_t>(g.i[e])],
                    g.normal[e], g.area[e]};
  if (!p.joint_rotation.empty()) {  // the rock's rotation on either side taken out (model/joint_rotation.hpp)
    const auto i = static_cast<std::size_t>(g.i[e]);
    const auto j = static_cast<std::size_t>(g.j[e]);
    const double s = g.crossing_at(e);
    const Vec3 w = s * p.joint_rotation[i] + (1.0 - s) * p.joint_rotation[j];
    k.du -= w.cross(p.x0[j] - p.x0[i]);
  }
  if (!g.du0.empty()) k.du += g.du0[e];
  return k;
}

// Adds the forces of the group's bonds to p.f (and |F| to magnitude, when given) and updates their history.
// Bonds that break are appended to events in increasing bond order. Runs the active kernel (kernels()), or
// the large-kinematics pass (kernels/large.hpp) when p.large_kinematics().
// With a window (a distributed step), only the bonds of its slabs.
template <class Group>
void add_joint_forces(Particles& p, Group& g, std::vector<JointEvent>& events, std::vector<double>* magnitude,
                      SlabRange window = {}) {
  using Law = typename Group::Law;
  if (p.large_kinematics()) return large_joint_forces(p, g, events, magnitude);
  std::get<JointForcesFn<Law>>(kernels().joint_forces)(p, g, events, magnitude, window);
}

// The force on i of joint bond e of group g (respond() is pure: evaluating it again does not change the
// history), in either kinematics.
template <class Group>
Vec3 joint_bond_force(const Particles& p, const Group& g, std::size_t e) {
  if (p.large_kinematics())
    return joint_released(g, e) ? Vec3(Vec3::Zero()) : large_joint_response(p, g, e).force;
  return g.laws[g.law[e]].respond(joint_kinematics(p, g, e), g.state[e]).force;
}

// The current vector from i to j of joint bond e (the reference one in small kinematics), for virial sums.
inline Vec3 joint_bond_vector(const Particles& p, const JointBonds& g, std::size_t e) {
  const auto i = static_cast<std::size_t>(g.i[e]);
  const auto j = static_cast<std::size_t>(g.j[e]);
  const Vec3 dx = p.x0[j] - p.x0[i];
  return p.large_kinematics() ? Vec3(dx + (p.u[j] - p.u[i])) : dx;
}

}  // namespace dlsm
