// The contact law (issue 15): two particles that are not joined by a bond (never were, or their bond was
// released) and are closer than the contact distance push each other apart and resist sliding by Coulomb
// friction. A small value type like the bond laws: it sees one contact's kinematics and history and returns
// the force and the new history; the engine keeps the histories (model/contacts.hpp).
//
// Sign conventions as for joint bonds: n is the unit vector from i to j, the returned force acts on i (j
// receives -force). overlap = contact distance - |x_j - x_i| (> 0: touching). slip is this step's increment
// of the tangential relative displacement of j with respect to i.
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>

#include "dlsm/core/params.hpp"
#include "dlsm/core/types.hpp"

namespace dlsm {

// The stiffness and friction of one contact, in N/m (already times the contact's representative area when
// they come from a joint's per-area stiffness).
struct ContactProperties {
  double kn = 0;
  double ks = 0;
  double tan_friction = 0;
};

struct ContactKinematics {
  Vec3 n;          // unit, from i to j
  double overlap;  // contact distance - current distance (> 0 in contact)
  Vec3 slip;       // this step's increment of the relative displacement of j with respect to i
};

// ContactState::flags bits.
inline constexpr std::uint8_t kContactTouching = 1;  // overlap > 0 in the last evaluation
inline constexpr std::uint8_t kContactSliding = 2;   // the Coulomb limit was reached in the last evaluation
inline constexpr std::uint8_t kContactApart = 4;  // seen at or beyond the contact distance (sphere contacts)

// The history of one contact: the tangential (shear) force on i, carried from step to step and turned into
// the current tangent plane; zero once the particles separate.
struct ContactState {
  Vec3 shear = Vec3::Zero();
  std::uint8_t flags = 0;
  // Sphere contacts: the distance the overlap is measured from (0 until touching): the contact distance,
  // or the pair's distance when it was first seen touching if that was closer (a pair that starts inside
  // the contact distance, such as two faces that stop facing each other, starts without a force).
  // Facing contacts: the overlap of the last evaluation while touching (how deep the next partner may be:
  // kernels/contact_forces.cpp).
  double rest = 0;
  bool touching() const { return (flags & kContactTouching) != 0; }
  bool sliding() const { return (flags & kContactSliding) != 0; }
};

struct ContactResponse {
  Vec3 force;  // on i from j; j receives -force
  ContactState state;
};

// Linear compression-only normal spring and an incremental Coulomb shear spring (the linear contact model
// of PFC and Yade):
//   F^n = -kn overlap n (pushes i away from j), only while overlap > 0;
//   F^s = (F^s_old turned into the plane normal to n, its magnitude kept) + ks slip_t, capped at
//         tan(phi) |F^n| (sliding); slip_t is the tangential part of slip.
// No cohesion, no tension: a contact that opens forgets its shear force.
struct LinearCoulombContact {
  static constexpr std::string_view kName = "linear_coulomb";

  DLSM_INLINE static ContactResponse respond(const ContactProperties& c, const ContactKinematics& k,
                                             const ContactState& s) {
    if (!(k.overlap > 0)) return {Vec3::Zero(), ContactState{}};
    const double fn = c.kn * k.overlap;
    // The old shear force, turned with the contact plane: its normal part removed, its magnitude kept.
    Vec3 shear = s.shear - s.shear.dot(k.n) * k.n;
    const double old_norm = s.shear.norm(), new_norm = shear.norm();
    if (new_norm > 0) shear *= old_norm / new_norm;
    shear += c.ks * (k.slip - k.slip.dot(k.n) * k.n);
    const double limit = c.tan_friction * fn;
    std::uint8_t flags = kContactTouching;
    const double norm = shear.norm();
    if (norm > limit) {
      shear = norm > 0 ? Vec3(shear * (limit / norm)) : Vec3(Vec3::Zero());
      flags |= kContactSliding;
    }
    return {-fn * k.n + shear, ContactState{shear, flags, s.rest}};
  }

  // Elastic energy stored in a contact: 1/2 kn overlap^2 + 1/2 |F^s|^2 / ks.
  static double energy(const ContactProperties& c, double overlap, const ContactState& s) {
    if (!(overlap > 0)) return 0.0;
    const double es = c.ks > 0 ? 0.5 * s.shear.squaredNorm() / c.ks : 0.0;
    return 0.5 * c.kn * overlap * overlap + es;
  }
};

// The [contact] keys, declared once (case reader, docs). Distances are in units of the particle size d.
struct ContactParams {
  double distance = 1.0;          // contact distance / d
  double skin = 0.3;              // Verlet skin / d
  double normal_stiffness = 0.0;  // N/m; 0: the rock's normal spring kn (softer material of the two)
  double shear_stiffness = 0.0;   // N/m; 0: half the contact's normal stiffness
  double friction_deg = 30.0;     // degrees
  double release_distance = 0.5;  // / d
  static const ParamTable<ContactParams>& params() {
    static const ParamTable<ContactParams> table{
        {"distance", &ContactParams::distance, 1.0, in_range(0.0, 1.5, true, false), "d",
         "contact distance in particle sizes",
         "two particles not joined by a bond touch when their centres are closer than this"},
        {"skin", &ContactParams::skin, 0.3, in_range(0.0, 1.0, true, false), "d",
         "Verlet skin in particle sizes",
         "pairs closer than distance + skin are listed; the list is rebuilt when a particle has moved more "
         "than half the skin since the last build"},
        {"normal_stiffness", &ContactParams::normal_stiffness, 0.0, non_negative(), "N/m",
         "normal stiffness of a contact between particles not separated by a joint",
         "0: the normal spring kn of the rock lattice (of the softer material of the two)"},
        {"shear_stiffness", &ContactParams::shear_stiffness, 0.0, non_negative(), "N/m",
         "shear stiffness of a contact between particles not separated by a joint",
         "0: half the contact's normal stiffness"},
        {"friction", &ContactParams::friction_deg, 30.0, in_range(0.0, 90.0, false, true), "degrees",
         "friction angle of a contact between particles not separated by a joint",
         "contacts across a joint take the joint's kn, ks (times the particle's face area) and friction"},
        {"release_distance", &ContactParams::release_distance, 0.5, in_range(0.0, 10.0, true, false), "d",
         "relative displacement at which a bond hands its pair over to contact detection",
         "a broken continuum bond is released once its particles moved this far apart (relative to their "
         "bonded positions, not in compression); a joint bond once it has slid or opened this far (its "
         "particles then touch the other side through facing contacts, along the joint's normal)"}};
    return table;
  }
};

}  // namespace dlsm
