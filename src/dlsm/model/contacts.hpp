// New contacts (issue 15): pairs of particles not joined by an active bond that come closer than the contact
// distance. Storage and detection; the forces are in kernels/contact_forces.hpp, the law in laws/contact.hpp.
//
// Detection is a Verlet list over current positions: every pair closer than distance + skin that no active
// bond joins (a continuum bond not released, intact or broken; a joint bond not released), found through a
// hashed cell grid (cells of distance + skin, O(N) per build, never all pairs), sorted by (i, j). It is
// rebuilt when a particle has moved more than half the skin since the last build, or a bond was released.
// A contact's history (its shear force) lives with its pair and is carried over a rebuild. Which pairs the
// list holds beyond those in contact does not change any result: only touching pairs add force, in (i, j)
// order, so a run is bitwise the same whenever the list is rebuilt, on any thread count, resumed or not.
//
// Properties: a pair whose particles both face the same joint (they ended a bond of that joint) takes that
// joint's kn, ks (per unit area, times the particle's face area, the lattice's volume per particle to the
// power 2/3: the tributary area a bond's A^D also represents) and friction; any other pair the [contact]
// values (by default the rock's normal spring and half of it in shear).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/laws/contact.hpp"

namespace dlsm {

struct Model;

struct ContactList {
  std::vector<Index> i, j;              // i < j, sorted by (i, j)
  std::vector<std::uint16_t> property;  // index into Contacts::properties
  std::vector<std::uint8_t> facing;     // 1: the two particles face the same joint from its two sides
  std::vector<ContactState> state;      // sphere contacts only (a facing pair's history is its particles')
  std::size_t size() const { return i.size(); }
  void clear() {
    i.clear();
    j.clear();
    property.clear();
    facing.clear();
    state.clear();
  }
};

// Contacts across a joint (facing contacts): a particle that faced a joint (it ended one of its bonds) and
// whose joint bonds are all released touches the other side through the particle of that side nearest to
// it in the plane of its own face (its face normal turned with its block). The overlap is measured along
// that normal against the two particles' distances from the joint, not between centres: a block sliding
// rigidly along a planar joint keeps the same overlap whichever particles face each other, at any
// orientation of the joint in the lattice (sphere contacts would make the lattice's steps and gaps into
// bumps of up to 0.13 d). Its shear history belongs to the particle and goes with it from partner to
// partner. A partner must be in front of the face, its own face parallel to it (within 14 degrees; a
// block turned onto another face, or past its joint, has particles beside or behind it:
// they, and facing pairs no particle takes as its partner, meet as sphere contacts). Each such particle
// carries half the area A^D of its joint bonds (so the two sides together carry
// the joint's area, as its bonds did: the hand-over keeps the joint's normal stiffness).
struct FacingContacts {
  std::vector<Vec3> normal;                 // per particle: unit, from it across its joint (reference)
  std::vector<double> gap;                  // per particle: its distance from the joint (reference)
  std::vector<double> area;                 // per particle: half the A^D of its joint bonds
  std::vector<std::uint16_t> active_bonds;  // per particle: joint bonds not released (at the last build)
  std::vector<ContactState> state;          // per particle: the history of its facing contact
  std::vector<Index> partner;               // per particle: its partner at the last evaluation, or -1
  std::vector<std::size_t> begin;           // CSR over particles of the listed facing pairs (both ends)
  std::vector<std::size_t> pairs;           // indices into ContactList
  bool any() const { return !normal.empty(); }
};

struct Contacts {
  bool enabled = false;
  double distance = 0;  // m
  double skin = 0;      // m
  // [0, n_materials^2): the [contact] values for a pair of materials (a * n + b); then one per joint.
  std::vector<ContactProperties> properties;
  std::size_t n_materials = 0;
  std::vector<std::uint16_t> material;  // per particle
  std::vector<std::uint16_t> joint;     // per particle: the joint it faces + 1, 0 for none
  ContactList list;
  FacingContacts facing;      // empty in a model without joint bonds
  double particle_size = 0;   // m: the lattice's d
  double facing_reach = 0;    // m: the largest centre distance of facing partners that must be listed
  double face_area = 0;       // m^2: a particle's share of a face (the lattice's volume per particle^(2/3))
  std::vector<Vec3> x_build;  // positions at the last build
  bool rebuild_needed = true;
  std::uint64_t builds = 0;
  std::uint64_t builds_on_release = 0;  // of them, those a bond's release asked for (the rest: motion)
  double build_seconds = 0;             // wall time spent building, for the bench and the summary
  double check_seconds = 0;  // wall time of the per-step test whether to rebuild (the largest motion)
  double force_seconds = 0;  // wall time of the contact force passes (sphere and facing), for the summary
  double max_overlap = 0;    // the largest interpenetration seen so far, m (kept by checkpoints)
  // The largest overlap a contact has been pushed into since it started touching, m (kept by checkpoints):
  // max_overlap less what a pair brought with it (a pair first seen inside the contact distance starts
  // there): what the contact springs failed to hold off.
  double max_push = 0;
  // The largest d - |r| of a touching pair so far, m (kept by checkpoints): max_overlap measures pairs that
  // face one joint across its faces (kernels/contact_forces.cpp, interpenetration), this between centres.
  double max_centre_overlap = 0;
  // The bonds by their lower particle (CSR): the partner and which bond (kind 0 continuum, k + 1 joint
  // group k; index in it), to leave out pairs an active bond joins.
  std::vector<std::size_t> bond_begin;
  std::vector<Index> bond_partner;
  std::vector<std::uint8_t> bond_kind;
  std::vector<std::size_t> bond_index;

  // The largest kn + ks of any contact, for the time step.
  double max_stiffness() const;
};

// Turns contact detection on for a model (from the case's [contact] values): sizes the bonds' released
// flags and sets their release distance, the properties, the bond adjacency. The solver refuses contacts
// in small kinematics.
void enable_contacts(Model& m, const ContactParams& params);

// True when the Verlet list must be rebuilt before the next force evaluation.
bool contacts_need_rebuild(const Model& m);

// Rebuilds the Verlet list from the current positions, keeping the history of pairs that stay listed.
void rebuild_contacts(Model& m);

}  // namespace dlsm
