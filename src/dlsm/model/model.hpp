// The model: lattice, materials, bodies, particles, continuum bonds and their laws, joints and their bonds.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "dlsm/core/error.hpp"
#include "dlsm/core/params.hpp"
#include "dlsm/lattice/lattice.hpp"
#include "dlsm/laws/law_list.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/contacts.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/model/joint_rotation.hpp"
#include "dlsm/model/particles.hpp"

namespace dlsm {

struct Material {
  std::string name;
  double E = 0;        // Young's modulus, Pa
  double nu = 0;       // Poisson's ratio
  double density = 0;  // kg/m^3
  // The continuum law's own parameters; law.index() is the law's index in ContinuumLaws.
  ContinuumParams law = ElastoBrittle::Params{};

  // E, nu and density, declared once (the law's parameters are declared by the law).
  static const ParamTable<Material>& params();
  std::string_view law_name() const { return ContinuumLaws::names[law.index()]; }
};

struct Body {
  std::string name;
  BodyShape shape;
  int material = 0;
  Index count = 0;                            // particles generated in this body
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // bounding box of its particle centres
};

// A continuum law of a model: the bonds between materials a <= b whose springs carry the lattice's weight w
// (LatticeKind::spring_weight: 1, or 2/3 for the second neighbours of bcc), with the surface correction of
// the bonds that lie in a free face (lattice.surface_correction, model/surface.hpp): each material's springs
// kn, ks become kn_factor kn, ks + ks_added kn (1 and 0 off the faces).
struct LawPair {
  int first = 0, second = 0;
  double weight = 1.0;
  double kn_factor = 1.0;
  double ks_added = 0.0;
  auto operator<=>(const LawPair&) const = default;
};

// Law index of `key` in `pairs` (Model::law_pairs), appended if new; `index` maps the pairs already there to
// their indices. A new pair beyond the 8-bit law index's 254 throws InputError(too_many(count)), count the
// number of pairs it would make.
template <class Message>
std::uint8_t law_pair_index(std::vector<LawPair>& pairs, std::map<LawPair, std::uint8_t>& index,
                            const LawPair& key, Message&& too_many) {
  if (const auto it = index.find(key); it != index.end()) return it->second;
  if (index.size() >= 255) throw InputError(too_many(index.size() + 1));
  const auto k = static_cast<std::uint8_t>(pairs.size());
  index.emplace(key, k);
  pairs.push_back(key);
  return k;
}

// The continuum law values of a model, one per material pair (and spring weight) present in the bonds, of the
// one law every material uses: std::variant<std::vector<L>...> over ContinuumLaws. Loops over the bonds visit
// it once (outside the bond loop) and run instantiated for that law.
using ContinuumLawTable = ContinuumLaws::Variant<std::vector>;

struct Model {
  LatticeSpec lattice;
  LatticeConstants constants{};
  std::vector<Material> materials;
  std::vector<Body> bodies;
  Particles particles;
  ContinuumBonds bonds;
  ContinuumLawTable laws;          // indexed by ContinuumBonds::law
  std::vector<LawPair> law_pairs;  // (material a <= material b, spring weight) of each law
  Vec3 lo, hi;                     // bounding box of all particle centres
  Vec3 box_lo, box_hi;             // bounding box of the bodies' shapes

  std::vector<Joint> joints;
  JointGroups joint_groups;  // the joint bonds, one group per joint law
  Contacts contacts;         // new contacts (issue 15; off unless the case has a [contact] table)
  // The particles whose local rotation the joint bonds take out, and their continuum bonds (empty unless
  // the solver removes it: small kinematics, solver.joint_rotation = "removed"; model/joint_rotation.hpp).
  RotationStencil rotation_stencil;

  // Rebuilds the joint laws from Model::joints[k].params (after a stage changes them).
  void update_joint_laws();
  // Recomputes spring stiffness and masses from the current material values (after a stage changes them).
  void update_materials();

  double diagonal() const { return (hi - lo).norm() + lattice.d; }
  std::size_t joint_bond_count() const;
  // The joint group of law L.
  template <class L>
  JointGroup<L>& joint_group() {
    return std::get<JointGroup<L>>(joint_groups);
  }
  template <class L>
  const JointGroup<L>& joint_group() const {
    return std::get<JointGroup<L>>(joint_groups);
  }
  // The continuum law values as law type L (which must be the model's law).
  template <class L>
  const std::vector<L>& continuum_laws() const {
    return std::get<std::vector<L>>(laws);
  }
  template <class L>
  std::vector<L>& continuum_laws() {
    return std::get<std::vector<L>>(laws);
  }
};

// Calls f(laws) with the model's continuum law table as std::vector<L> (one dispatch, outside the bond
// loops).
template <class M, class F>
decltype(auto) with_continuum_laws(M& model, F&& f) {
  return std::visit(std::forward<F>(f), model.laws);
}

// Generates the particles of every body (a lattice point belongs to the first body that contains it),
// their bonds, cuts the bonds crossed by the joints' triangles into joint bonds, partitions both kinds into
// slabs and computes the local-strain moment matrices (continuum bonds only). Throws InputError for a body
// with no particles, for a joint that cuts no bond, and for materials of different continuum laws.
Model build_model(const LatticeSpec& lattice, std::vector<Material> materials, std::vector<Body> bodies,
                  std::vector<Joint> joints = {});

}  // namespace dlsm
