// The forces of the new contacts (issue 15; model/contacts.hpp holds them, laws/contact.hpp is their law).
#pragma once

#include <cstddef>
#include <vector>

#include "dlsm/model/contacts.hpp"
#include "dlsm/model/particles.hpp"

namespace dlsm {

struct ContactCounts {
  std::size_t touching = 0;
  std::size_t sliding = 0;
  double max_overlap = 0;  // m, over the touching pairs now
};

// Evaluates every listed pair at the current positions (the slip of a step: the relative velocity that
// moved the particles there times dt), updates the histories, and adds the forces of the touching pairs to
// p.f (and |F| to magnitude, when given) in list order, (i, j): the pairs are evaluated in parallel into a
// per-pair array and added serially, so the result is bitwise the same for any thread count. Also raises
// Contacts::max_overlap.
ContactCounts add_contact_forces(Particles& p, Contacts& c, double dt, std::vector<double>* magnitude);

// Touching and sliding pairs and the largest overlap, at the current positions and histories (no update).
ContactCounts count_contacts(const Particles& p, const Contacts& c);

// Elastic energy stored in the contacts (their last evaluated histories).
double contact_energy(const Particles& p, const Contacts& c);

// The facing contacts now touching (model/contacts.hpp FacingContacts), for outputs.
struct FacingForce {
  Index i, j;  // the particle and its partner across the joint
  Vec3 n;      // the contact's normal (i's face normal turned with its block)
  Vec3 force;  // on i
  bool sliding;
};
std::vector<FacingForce> facing_forces(const Particles& p, const Contacts& c);

// The force on i of listed pair k at the current positions and its history (for outputs; zero when apart).
Vec3 contact_force(const Particles& p, const Contacts& c, std::size_t k);

}  // namespace dlsm
