// Joints and joint (discontinuum) bonds: continuum bonds cut by a joint triangle (Eqs. 12-23). Each joint
// names its law through its parameters (a JointParams alternative); its bonds live in that law's JointGroup,
// one group per law of JointLaws. Every group stores the same geometry (JointBonds: ends, n^D oriented from i
// to j, A^D, the joint and triangle that cut it) plus its law's State per bond and one law value per joint.
// Like continuum bonds they are stored grouped by slab (BondSlabs) for race-free, thread-count-independent
// scatter.
#pragma once

#include <cstddef>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/joints/geometry.hpp"
#include "dlsm/laws/law_list.hpp"
#include "dlsm/model/bonds.hpp"

namespace dlsm {

struct Joint {
  std::string name;
  JointParams params;  // the law's parameters; params.index() is the law's index in JointLaws
  std::vector<joints::JointSurface> surfaces;  // one, or one per plane of a joint set
  // Filled by the cutting:
  std::size_t triangles = 0;
  std::size_t bonds_cut = 0;
  std::size_t triangles_without_bonds = 0;
  std::size_t pooled_triangles = 0;        // narrow triangles whose area went to their surface's bonds
  std::size_t kept_around_edges = 0;       // bonds through a corner where two of its faces meet, left intact
  std::size_t surfaces_without_bonds = 0;  // surfaces with area that cut no bond (of a joint set, say)
  double lost_area = 0;         // area of the triangles that no bond represents, on surfaces that cut bonds
  double represented_area = 0;  // sum of A^D
  double area_in_model = 0;     // area of the surfaces inside the model's box

  std::size_t law() const { return params.index(); }
  std::string_view law_name() const { return JointLaws::names[law()]; }
};

struct JointBonds {
  std::vector<Index> i, j;
  std::vector<std::uint16_t> joint;    // index into Model::joints
  std::vector<std::uint16_t> law;      // index into the group's laws (the k-th joint of this law)
  std::vector<std::int32_t> triangle;  // triangle (within its surface) that cut the bond
  std::vector<Vec3> normal;            // n^D, from i to j
  std::vector<double> area;            // A^D
  std::vector<double> crossing;        // where the joint crosses it, the fraction of the way from i to j
  // In-situ pre-deformation (empty unless a stage set an initial stress): added to u_j - u_i so that the
  // joint carries the initial traction at zero displacement.
  std::vector<Vec3> du0;
  // With contacts (model/contacts.hpp; empty without): 1 once the bond has handed its pair over to contact
  // detection (slid or opened release_distance); it then has no force, and its particles touch the other side
  // through facing contacts (kernels/large.hpp large_joint_response).
  std::vector<std::uint8_t> released;
  double release_distance = 0;  // m
  std::size_t releases = 0;     // bonds released so far (a new one makes the contacts rebuild their list)
  BondSlabs slabs;

  std::size_t size() const { return i.size(); }
  // Where the joint crosses bond e, from i (the middle for bonds stored without it).
  double crossing_at(std::size_t e) const { return crossing.empty() ? 0.5 : crossing[e]; }
};

// The bonds of every joint of one law.
template <class L>
struct JointGroup : JointBonds {
  static_assert(JointLaw<L>);
  using Law = L;
  using State = typename L::State;
  std::vector<State> state;  // per bond
  std::vector<L> laws;       // per joint of this law, indexed by JointBonds::law
};

// One group per joint law, in JointLaws order (group k holds the joints whose params.index() is k).
using JointGroups = JointLaws::Tuple<JointGroup>;

// Calls f(group) for every joint group, in JointLaws order.
template <class Groups, class F>
void for_each_group(Groups& groups, F&& f) {
  std::apply([&](auto&... g) { (f(g), ...); }, groups);
}

// Calls f(group) for the group of law index k.
template <class Groups, class F>
void with_group(Groups& groups, std::size_t k, F&& f) {
  [&]<std::size_t... K>(std::index_sequence<K...>) {
    ((K == k ? (void)f(std::get<K>(groups)) : (void)0), ...);
  }
  (std::make_index_sequence<std::tuple_size_v<std::remove_const_t<Groups>>>{});
}

}  // namespace dlsm
