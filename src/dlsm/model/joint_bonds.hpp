// Joint (discontinuum) bonds: continuum bonds cut by a joint triangle (Eqs. 12-23). Each carries the
// joint normal n^D (oriented from i to j), its representative area A^D and the history of its law.
// Like continuum bonds they are stored grouped by slab (BondSlabs) for race-free, thread-count-independent
// scatter.
#pragma once

#include <string>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/joints/geometry.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/physics/joint_laws.hpp"

namespace dlsm {

enum class JointLawKind { kMohrCoulomb, kURD };

struct Joint {
  std::string name;
  JointLawKind law = JointLawKind::kMohrCoulomb;
  JointProperties props;
  std::vector<joints::JointSurface> surfaces;  // one, or one per plane of a joint set
  // Filled by the cutting:
  std::size_t triangles = 0;
  std::size_t bonds_cut = 0;
  std::size_t triangles_without_bonds = 0;
  double represented_area = 0;  // sum of A^D
  double area_in_model = 0;     // area of the surfaces inside the model's box
};

struct JointBonds {
  std::vector<Index> i, j;
  std::vector<std::uint16_t> joint;    // index into Model::joints
  std::vector<std::uint16_t> law;      // index into the law table of this group
  std::vector<std::int32_t> triangle;  // triangle (within its surface) that cut the bond
  std::vector<Vec3> normal;            // n^D, from i to j
  std::vector<double> area;            // A^D
  std::vector<JointState> state;
  // In-situ pre-deformation (empty unless a stage set an initial stress): added to u_j - u_i so that the
  // joint carries the initial traction at zero displacement.
  std::vector<Vec3> du0;
  BondSlabs slabs;

  std::size_t size() const { return i.size(); }
};

}  // namespace dlsm
