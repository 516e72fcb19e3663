// What every joint (discontinuum) bond law sees and returns, the concept a joint law must satisfy, and the
// Coulomb machinery (tension cut-off, Coulomb limit) that the paper's two joint laws share. A joint law is a
// small value type: it sees the kinematics of one bond and its history and returns the force and the new
// history; the engine keeps each law's State in a flat per-bond array of its own joint group.
//
// Sign conventions: du = u_j - u_i, n^D is the unit joint normal oriented from i to j, s = du.n is the normal
// stretch (s > 0 opening / tension, s < 0 closing / compression), and the returned force acts on particle i
// from j (particle j receives -force): F = kn^D s n + F^s with kn^D = kn A^D.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <string_view>
#include <tuple>

#include "dlsm/core/orientation.hpp"
#include "dlsm/core/params.hpp"
#include "dlsm/core/types.hpp"
#include "dlsm/laws/contact.hpp"

namespace dlsm {

// Kinematics of a joint bond (i -> j).
struct JointKinematics {
  Vec3 du;      // u_j - u_i
  Vec3 n;       // joint normal n^D, unit, oriented from i to j
  double area;  // representative area A^D (Eq. 23)
};

// JointFlags::flags bits.
inline constexpr std::uint8_t kJointBroken = 1;  // lost its sigma_t and c: 0 from now on (sticky); a joint
                                                 // without either never breaks

inline constexpr std::uint8_t kJointSliding = 2;  // the Coulomb limit was reached in this evaluation
inline constexpr std::uint8_t kJointOpen = 4;     // in tension beyond the cut-off: no contact, no force

// JointResponse::event values.
inline constexpr std::uint8_t kJointNoEvent = 0;
inline constexpr std::uint8_t kJointBrokeTension = 1;
inline constexpr std::uint8_t kJointBrokeShear = 2;

// The part of every joint law's State that outputs and counts read: broken, sliding, open.
struct JointFlags {
  std::uint8_t flags = 0;  // kJointBroken | kJointSliding | kJointOpen
  bool broken() const { return (flags & kJointBroken) != 0; }
  bool sliding() const { return (flags & kJointSliding) != 0; }
  bool open() const { return (flags & kJointOpen) != 0; }
};

// One member of a law's State, named for checkpoints: a State lists its members once, as a tuple of these
// (fields()), and the checkpoint writes, reads and digests each as its own dataset. Members are uint8_t,
// double or Vec3.
template <class Member>
struct StateField {
  const char* name;
  Member member;
};
template <class Member>
StateField(const char*, Member) -> StateField<Member>;

template <class State>
struct JointResponse {
  Vec3 force;          // force on particle i from j; particle j receives -force
  State state;         // history after this evaluation
  std::uint8_t event;  // kJointNoEvent, kJointBrokeTension or kJointBrokeShear (intact -> broken now)
};

// A joint law:
//   kName, kSummary        its name in the case file (joints.law) and a one-line description for the docs
//   Params, params()       its parameters per joint, declared once (case file, stage changes, validation,
//   docs) State, State::fields() its per-bond history (derived from JointFlags) and the members a checkpoint
//   keeps respond, energy        force and new history of one bond; elastic energy stored in it stiffness()
//   an upper bound of (kn + ks) per unit area over the law's range, for the time step deformation_for(n, t)
//   the displacement jump at which a bond of normal n carries the traction t per unit
//                          area (compressive normal part and shear): the in-situ pre-deformation
template <class L>
concept JointLaw = requires(const L& law, const JointKinematics& k, const typename L::State& s,
                            const Vec3& v) {
  { L::kName } -> std::convertible_to<std::string_view>;
  { L::kSummary } -> std::convertible_to<std::string_view>;
  { L::params() } -> std::same_as<const ParamTable<typename L::Params>&>;
  requires std::derived_from<typename L::State, JointFlags>;
  L::State::fields();
  { law.properties() } -> std::same_as<const typename L::Params&>;
  { law.respond(k, s) } -> std::same_as<JointResponse<typename L::State>>;
  { law.energy(k, s) } -> std::convertible_to<double>;
  { law.stiffness() } -> std::convertible_to<double>;
  { law.deformation_for(v, v) } -> std::same_as<Vec3>;
  { law.contact(1.0) } -> std::same_as<ContactProperties>;
};

// Normal stretch s = du.n (Eq. 9 is s n) and shear deformation u^s = du - (du.n) n (Eq. 10).
inline double joint_normal_stretch(const JointKinematics& k) {
  return k.du.dot(k.n);
}
inline Vec3 joint_shear_deformation(const JointKinematics& k) {
  return k.du - k.du.dot(k.n) * k.n;
}

// Parameters of the linear Coulomb joints (Mohr-Coulomb, URD).
struct CoulombParams {
  double kn = 0;                // normal stiffness kn^J, Pa/m
  double ks = 0;                // shear stiffness ks^J, Pa/m
  double tensile_strength = 0;  // sigma_t^J, Pa
  double cohesion = 0;          // c^J, Pa
  double friction_deg = 0;      // phi^J, degrees
};

// The table entries of CoulombParams, for the table of any P derived from it.
template <class P>
ParamTable<P> coulomb_param_table() {
  return {
      {"kn", &P::kn, std::nullopt, positive(), "Pa/m", "joint normal stiffness", "kn^J; a bond gets kn A^D"},
      {"ks", &P::ks, std::nullopt, positive(), "Pa/m", "joint shear stiffness", "ks^J; a bond gets ks A^D"},
      {"friction", &P::friction_deg, std::nullopt, in_range(0.0, 90.0, false, true), "degrees",
       "friction angle", "phi^J"},
      {"cohesion", &P::cohesion, 0.0, non_negative(), "Pa", "cohesion", "c^J, lost once the bond breaks"},
      {"tensile_strength", &P::tensile_strength, 0.0, non_negative(), "Pa", "tensile strength",
       "sigma_t^J, lost once the bond breaks"}};
}

namespace detail {

inline double tan_deg(double deg) {
  return std::tan(radians(deg));
}

// Outcome of the tension cut-off and the Coulomb limit shared by the Coulomb laws (Eqs. 29-30, 35, 42).
struct JointStep {
  Vec3 fn = Vec3::Zero();  // normal force on i
  Vec3 fs = Vec3::Zero();  // shear force on i
  double fc = 0;           // compressive normal force magnitude F_c (0 in tension or when open)
  bool broken = false;     // after this evaluation
  bool open = false;
  bool sliding = false;
  std::uint8_t event = kJointNoEvent;
};

// s_eff: effective normal stretch (du.n minus dilation). trial: elastic trial shear force on i.
inline JointStep joint_step(const CoulombParams& p, double tan_phi, double area, const Vec3& n, double s_eff,
                            const Vec3& trial, bool was_broken) {
  JointStep r;
  r.broken = was_broken;
  // Breaking is the loss of a tensile strength or cohesion the joint has: a joint with neither never breaks
  // (no event, no broken flag); it only opens and slides.
  const bool can_break = !was_broken && (p.tensile_strength > 0 || p.cohesion > 0);
  const double kn_d = p.kn * area;
  // Tension cut-off (Eqs. 29/35): open when k_n^D s >= sigma_t A^D with sigma_t = 0 once broken. Only a
  // positive stretch can open the joint, so a joint with sigma_t = 0 does not break at rest (s = 0).
  const double sigma_t = was_broken ? 0.0 : p.tensile_strength;
  if (s_eff > 0 && kn_d * s_eff >= sigma_t * area) {
    r.open = true;
    if (can_break) {
      r.event = kJointBrokeTension;
      r.broken = true;
    }
    return r;
  }
  r.fn = kn_d * s_eff * n;
  r.fc = std::max(0.0, -kn_d * s_eff);
  // Coulomb limit (Eqs. 30/42): |F^s| <= c A^D + F_c tan(phi), c = 0 once broken. Exceeding it breaks an
  // intact joint (cohesion lost at once) and the shear force is the residual friction along the trial.
  const double cohesion = was_broken ? 0.0 : p.cohesion;
  const double limit = cohesion * area + r.fc * tan_phi;
  const double t = trial.norm();
  if (t > limit) {
    if (can_break) {
      r.event = kJointBrokeShear;
      r.broken = true;
      if (s_eff > 0) {  // tension was carried only by the intact bond: the joint opens now
        r.open = true;
        r.fn = Vec3::Zero();
        return r;
      }
    }
    r.sliding = true;
    r.fs = trial * (r.fc * tan_phi / t);
  } else {
    r.fs = trial;
  }
  return r;
}

inline std::uint8_t joint_flags(const JointStep& s) {
  return static_cast<std::uint8_t>((s.broken ? kJointBroken : 0) | (s.sliding ? kJointSliding : 0) |
                                   (s.open ? kJointOpen : 0));
}

// Elastic energy of the two linear springs: 1/2 kn^D s_eff^2 (when in contact) + 1/2 |F^s|^2 / ks^D.
inline double joint_energy(const CoulombParams& p, double area, double s_eff, const JointStep& s) {
  if (s.open) return 0.0;
  const double ks_d = p.ks * area;
  const double shear = ks_d > 0 ? 0.5 * s.fs.squaredNorm() / ks_d : 0.0;
  return 0.5 * p.kn * area * s_eff * s_eff + shear;
}

// The pre-deformation of a linear joint carrying traction t on normal n: (t.n / kn) n + t_shear / ks.
inline Vec3 linear_deformation_for(const CoulombParams& p, const Vec3& n, const Vec3& t) {
  const double snn = t.dot(n);
  return snn / p.kn * n + (t - snn * n) / p.ks;
}

}  // namespace detail
}  // namespace dlsm
