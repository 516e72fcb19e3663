// Whole-model measures for histories and outputs: elastic energies (deterministic sums) and the virial
// stress of every particle.
#pragma once

#include <utility>
#include <vector>

#include "dlsm/core/parallel.hpp"
#include "dlsm/kernels/continuum_forces.hpp"
#include "dlsm/kernels/joint_forces.hpp"

namespace dlsm {

// Elastic energy stored in the continuum bonds (in either kinematics).
template <ContinuumLaw Law>
double bond_energy(const Particles& p, const ContinuumBonds& b, const std::vector<Law>& laws) {
  if (p.large_kinematics())
    return deterministic_sum(b.size(), [&](std::size_t e) {
      return continuum_released(b, e) ? 0.0 : laws[b.law[e]].energy(large_kinematics(p, b, e).k, b.state[e]);
    });
  return deterministic_sum(
      b.size(), [&](std::size_t e) { return laws[b.law[e]].energy(kinematics(p, b, e), b.state[e]); });
}

// Elastic energy stored in the bonds of one joint group (in either kinematics).
template <class Group>
double joint_energy(const Particles& p, const Group& g) {
  if (p.large_kinematics())
    return deterministic_sum(g.size(), [&](std::size_t e) {
      if (joint_released(g, e) || large_joint_response(p, g, e).release) return 0.0;
      return g.laws[g.law[e]].energy(large_joint_kinematics(p, g, e).k, g.state[e]);
    });
  return deterministic_sum(g.size(), [&](std::size_t e) {
    return g.laws[g.law[e]].energy(joint_kinematics(p, g, e), g.state[e]);
  });
}

// The force on i of continuum bond e and the bond vector i -> j it acts over (the reference one in small
// kinematics, the current one in large), for virial sums and bond outputs.
template <ContinuumLaw Law>
std::pair<Vec3, Vec3> continuum_bond_force(const Particles& p, const ContinuumBonds& b,
                                           const std::vector<Law>& laws, std::size_t e) {
  if (p.large_kinematics()) {
    const LargeContinuumBond lb = large_kinematics(p, b, e);
    if (continuum_released(b, e)) return {Vec3::Zero(), lb.d};
    return {to_current(lb, laws[b.law[e]].respond(lb.k, b.state[e]).force), lb.d};
  }
  const auto k = kinematics(p, b, e);
  return {laws[b.law[e]].respond(k, b.state[e]).force, k.n * k.l};
}

// Virial sums of the continuum bonds, sum_b F_ij (x) (x_j - x_i) per particle (x_j - x_i: the reference
// bond vector in small kinematics, the current one in large).
template <ContinuumLaw Law>
std::vector<Mat3> continuum_virial(const Particles& p, const ContinuumBonds& b,
                                   const std::vector<Law>& laws) {
  std::vector<Mat3> acc(p.x0.size(), Mat3::Zero());
  for_each_bond_by_slab(b, [&](std::size_t e) {
    const auto i = static_cast<std::size_t>(b.i[e]);
    const auto j = static_cast<std::size_t>(b.j[e]);
    const auto [f, dx] = continuum_bond_force(p, b, laws, e);  // on i from j
    const Mat3 fx = f * dx.transpose();
    acc[i] += fx;  // on j: (-f) (x) (-(dx)) is the same tensor
    acc[j] += fx;
  });
  return acc;
}

// Adds the joint group's share of the virial sums to acc.
template <class Group>
void add_joint_virial(const Particles& p, const Group& g, std::vector<Mat3>& acc) {
  for_each_bond_by_slab(g, [&](std::size_t e) {
    const auto i = static_cast<std::size_t>(g.i[e]);
    const auto j = static_cast<std::size_t>(g.j[e]);
    const Mat3 fx = joint_bond_force(p, g, e) * joint_bond_vector(p, g, e).transpose();
    acc[i] += fx;
    acc[j] += fx;
  });
}

// Virial stress of each particle, tension positive: sigma_i = 1/(2 V_i) sum_b F_ij (x) (x_j - x_i) (V_i the
// reference volume).
std::vector<Sym3> virial_to_stress(const Particles& p, const std::vector<Mat3>& acc);

}  // namespace dlsm
