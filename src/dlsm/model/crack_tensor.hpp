// Oda's crack tensors of a model's joints (Oda 1984, 1986), from the bonds that represent them: what a
// rock engineer compares a jointed model's moduli with (the non-interacting crack estimate).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dlsm/core/types.hpp"

namespace dlsm {

struct Model;

struct JointCrackTensor {
  std::string joint;
  // F_ij = (1/V) sum A^D n_i n_j over the joint's bonds, V the particles' volume (1/m): its trace is the
  // joint's area per unit volume inside the model, P32.
  Sym3 second;
  // The fourth-order tensor along the axes, F_iiii = (1/V) sum A^D n_i^4 (no sum over i), 1/m.
  Vec3 fourth_axes = Vec3::Zero();
  // The compliance the joint adds along each axis for a uniaxial stress along it, 1/Pa:
  // F_iiii / kn + (F_ii - F_iiii) / ks. For a persistent set of spacing s at angle beta between the axis and
  // its normal: cos^4(beta) / (kn s) + cos^2(beta) sin^2(beta) / (ks s), the equivalent continuum of Goodman
  // and of Amadei & Goodman. kn: the law's normal stiffness (Barton-Bandis: its initial kni); empty for a
  // law without one.
  std::optional<Vec3> added_compliance;
};

// One entry per joint of the model, in Model::joints order.
std::vector<JointCrackTensor> crack_tensors(const Model& m);

}  // namespace dlsm
