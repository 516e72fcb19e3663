// The solver's own case keys ([solver]): declared once, read by the case reader (io/case.cpp) and listed by
// the generated docs (run/docs.cpp). A light header: the case spec includes it.
#pragma once

#include <cstdint>

#include "dlsm/core/params.hpp"

namespace dlsm {

// How the bonds see the motion (solver.kinematics): small, the paper's linearised springs (reference bond
// directions and lengths, the strain sym(grad u)); large, kernels/large.hpp (the current bond vector and
// length, the strain with each particle's rigid rotation removed, joint normals turning with their blocks:
// any rigid motion of any size gives no force).
enum class Kinematics : std::uint8_t { kSmall = 0, kLarge = 1 };

// What a joint bond's springs act on in small kinematics (solver.joint_rotation): the relative displacement
// with the rock's local rotation on either side removed (model/joint_rotation.hpp), or all of it (the paper's
// Eq. 29, which a rigid rotation loads).
enum class JointRotation : std::uint8_t { kKept = 0, kRemoved = 1 };

// The [solver] keys that are the solver's own, declared once: the case reader and the generated docs
// (docs/CASE_FILE.md) read them from here.
struct SolverParams {
  double safety_factor = 0.5;
  Kinematics kinematics = Kinematics::kSmall;
  JointRotation joint_rotation = JointRotation::kKept;
  // The numeric keys (safety_factor).
  static const ParamTable<SolverParams>& params();
  // solver.kinematics: its values in Kinematics order (the first is the default).
  static const ChoiceParam& kinematics_choice();
  // solver.joint_rotation: its values in JointRotation order (the first is the default).
  static const ChoiceParam& joint_rotation_choice();
};

}  // namespace dlsm
