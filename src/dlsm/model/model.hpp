// The model: lattice, materials, bodies, particles, continuum bonds and their laws.
#pragma once

#include <string>
#include <vector>

#include "dlsm/lattice/lattice.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/model/particles.hpp"
#include "dlsm/physics/laws.hpp"

namespace dlsm {

struct Material {
  std::string name;
  double E = 0;           // Young's modulus, Pa
  double nu = 0;          // Poisson's ratio
  double density = 0;     // kg/m^3
  double un_star = kInf;  // normal (tensile) deformation at break, m
  double us_star = kInf;  // shear deformation at break, m
};

struct Body {
  std::string name;
  BodyShape shape;
  int material = 0;
  Index count = 0;  // particles generated in this body
  Vec3 lo, hi;      // bounding box of its particle centres
};

struct Model {
  LatticeSpec lattice;
  LatticeConstants constants{};
  std::vector<Material> materials;
  std::vector<Body> bodies;
  Particles particles;
  ContinuumBonds bonds;
  std::vector<ElastoBrittle> laws;             // one per material pair present in the bonds
  std::vector<std::pair<int, int>> law_pairs;  // (material a <= material b) of each law
  Vec3 lo, hi;                                 // bounding box of all particle centres
  Vec3 box_lo, box_hi;                         // bounding box of the bodies' shapes

  std::vector<Joint> joints;
  JointBonds joint_mc;                    // joint bonds with the Mohr-Coulomb law (Eqs. 29-32)
  JointBonds joint_urd;                   // joint bonds with the URD law (Eqs. 33-43)
  std::vector<MohrCoulombJoint> mc_laws;  // one per joint, indexed by JointBonds::law
  std::vector<URDJoint> urd_laws;

  // Rebuilds the joint laws from Model::joints[k].props (after a stage changes them).
  void update_joint_laws();

  // Recomputes spring stiffness and masses from the current material values (after a stage changes them).
  void update_materials();
  double diagonal() const { return (hi - lo).norm() + lattice.d; }
};

// Generates the particles of every body (a lattice point belongs to the first body that contains it),
// their bonds, cuts the bonds crossed by the joints' triangles into joint bonds, partitions both kinds into
// slabs and computes the local-strain moment matrices (continuum bonds only). Throws InputError for a body
// with no particles and for a joint that cuts no bond.
Model build_model(const LatticeSpec& lattice, std::vector<Material> materials, std::vector<Body> bodies,
                  std::vector<Joint> joints = {});

}  // namespace dlsm
