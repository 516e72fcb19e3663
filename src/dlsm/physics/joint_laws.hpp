// Constitutive laws of joint (discontinuum-based) bonds as small value types, in the style of laws.hpp:
// a law sees the kinematics of one bond and its history, and returns the force and the new history. It
// has no access to storage; the engine keeps JointState in flat per-bond arrays.
//
//   MohrCoulombJoint: the simplified Coulomb model of Eqs. 29-32 (path independent, elastic-perfectly
//                     plastic in shear with a tension cut-off, brittle loss of sigma_t and c).
//   URDJoint:         the Unloading-Reloading-Dilation model of Eqs. 33-43, incremental in the shear
//                     spring (elastic/plastic split) with a dilational normal deformation.
//
// Sign conventions (those of laws.hpp): du = u_j - u_i, n^D is the unit joint normal oriented from i to j,
// s = du.n is the normal stretch (s > 0 opening / tension, s < 0 closing / compression), and the returned
// force acts on particle i from j (particle j receives -force): F = kn^D s n + F^s with kn^D = kn A^D.
//
// Deliberately independent of laws.hpp and bonds.hpp: only core/types.hpp, Eigen and the standard library.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <numbers>
#include <stdexcept>

#include "dlsm/core/types.hpp"

namespace dlsm {

// Kinematics of a joint bond (i -> j).
struct JointKinematics {
  Vec3 du;      // u_j - u_i
  Vec3 n;       // joint normal n^D, unit, oriented from i to j
  double area;  // representative area A^D (Eq. 23)
};

// JointState::flags bits.
inline constexpr std::uint8_t kJointBroken = 1;   // sigma_t = c = 0 from now on (sticky)
inline constexpr std::uint8_t kJointSliding = 2;  // the Coulomb limit was reached in this evaluation
inline constexpr std::uint8_t kJointOpen = 4;     // in tension beyond the cut-off: no contact, no force

// JointResponse::event values.
inline constexpr std::uint8_t kJointNoEvent = 0;
inline constexpr std::uint8_t kJointBrokeTension = 1;
inline constexpr std::uint8_t kJointBrokeShear = 2;

// Per-bond history carried from one step to the next. MohrCoulombJoint uses only `flags`; it copies the
// other members through unchanged.
struct JointState {
  std::uint8_t flags = 0;             // kJointBroken | kJointSliding | kJointOpen
  Vec3 us_elastic = Vec3::Zero();     // URD: elastic shear deformation u^se of the previous step (Eq. 43)
  Vec3 us_total_prev = Vec3::Zero();  // URD: total shear deformation u^s of the previous step (Eq. 39)
  double dilation = 0;                // URD: dilational normal deformation u_dl^n of the previous step

  bool broken() const { return (flags & kJointBroken) != 0; }
  bool sliding() const { return (flags & kJointSliding) != 0; }
  bool open() const { return (flags & kJointOpen) != 0; }
};

struct JointResponse {
  Vec3 force;          // force on particle i from j; particle j receives -force
  JointState state;    // history after this evaluation
  std::uint8_t event;  // kJointNoEvent, kJointBrokeTension or kJointBrokeShear (intact -> broken now)
};

// Joint parameters (per unit area; the bond's stiffness is kn^D = kn A^D, ks^D = ks A^D, Eqs. 31-32).
struct JointProperties {
  double kn = 0;                 // normal stiffness kn^J, Pa/m (> 0)
  double ks = 0;                 // shear stiffness ks^J, Pa/m (> 0)
  double tensile_strength = 0;   // sigma_t^J, Pa (>= 0)
  double cohesion = 0;           // c^J, Pa (>= 0)
  double friction_deg = 0;       // phi^J, degrees in [0, 90)
  double dilation_deg = 0;       // psi, degrees in [0, 90) (URD only)
  double dilation_limit = kInf;  // u_dl^cs, m (>= 0): |u^s| beyond which dilation stops growing (URD only)
};

// Normal stretch s = du.n (Eq. 9 is s n) and shear deformation u^s = du - (du.n) n (Eq. 10).
inline double joint_normal_stretch(const JointKinematics& k) {
  return k.du.dot(k.n);
}
inline Vec3 joint_shear_deformation(const JointKinematics& k) {
  return k.du - k.du.dot(k.n) * k.n;
}

template <class L>
concept JointLaw = requires(const L& law, const JointKinematics& k, const JointState& s) {
  { law.respond(k, s) } -> std::same_as<JointResponse>;
  { law.energy(k, s) } -> std::convertible_to<double>;
};

namespace detail {

inline double tan_deg(double deg) {
  return std::tan(deg * std::numbers::pi / 180.0);
}

inline void check_joint_properties(const JointProperties& p) {
  const bool ok = p.kn > 0 && p.ks > 0 && p.tensile_strength >= 0 && p.cohesion >= 0 && p.friction_deg >= 0 &&
                  p.friction_deg < 90 && p.dilation_deg >= 0 && p.dilation_deg < 90 && p.dilation_limit >= 0;
  if (!ok) {
    throw std::invalid_argument(
        "JointProperties: need kn > 0, ks > 0, tensile_strength >= 0, cohesion >= 0, "
        "0 <= friction_deg < 90, 0 <= dilation_deg < 90, dilation_limit >= 0");
  }
}

// Outcome of the tension cut-off and the Coulomb limit shared by both laws (Eqs. 29-30, 35, 42).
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
inline JointStep joint_step(const JointProperties& p, double tan_phi, double area, const Vec3& n,
                            double s_eff, const Vec3& trial, bool was_broken) {
  JointStep r;
  r.broken = was_broken;
  const double kn_d = p.kn * area;
  // Tension cut-off (Eqs. 29/35): open when k_n^D s >= sigma_t A^D with sigma_t = 0 once broken. Only a
  // positive stretch can open the joint, so a joint with sigma_t = 0 does not break at rest (s = 0).
  const double sigma_t = was_broken ? 0.0 : p.tensile_strength;
  if (s_eff > 0 && kn_d * s_eff >= sigma_t * area) {
    r.open = true;
    if (!was_broken) r.event = kJointBrokeTension;
    r.broken = true;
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
    if (!was_broken) {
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

// Elastic energy of the two springs: 1/2 kn^D s_eff^2 (when in contact) + 1/2 |F^s|^2 / ks^D.
inline double joint_energy(const JointProperties& p, double area, double s_eff, const JointStep& s) {
  if (s.open) return 0.0;
  const double ks_d = p.ks * area;
  const double shear = ks_d > 0 ? 0.5 * s.fs.squaredNorm() / ks_d : 0.0;
  return 0.5 * p.kn * area * s_eff * s_eff + shear;
}

}  // namespace detail

// Simplified Coulomb joint (Eqs. 29-32): F^n = kn^D u^n unless the tension cut-off is reached (then no
// force), F^s = ks^D u^s (total shear deformation) limited by c A^D + F_c tan(phi). Path independent except
// for the sticky broken flag, hence it cannot represent unloading after sliding (see URDJoint).
class MohrCoulombJoint {
 public:
  explicit MohrCoulombJoint(const JointProperties& p) : p_(p), tan_phi_(detail::tan_deg(p.friction_deg)) {
    detail::check_joint_properties(p);
  }

  const JointProperties& properties() const { return p_; }
  double tan_friction() const { return tan_phi_; }

  JointResponse respond(const JointKinematics& k, const JointState& state) const {
    const detail::JointStep s = step(k, state);
    JointState next = state;
    next.flags = detail::joint_flags(s);
    return {s.fn + s.fs, next, s.event};
  }

  // Elastic energy stored in the bond after respond(k, state): 1/2 kn^D s^2 + 1/2 |F^s|^2 / ks^D (zero when
  // open). In the elastic regime its gradient with respect to du is the force.
  double energy(const JointKinematics& k, const JointState& state) const {
    return detail::joint_energy(p_, k.area, joint_normal_stretch(k), step(k, state));
  }

 private:
  detail::JointStep step(const JointKinematics& k, const JointState& state) const {
    const Vec3 trial = (p_.ks * k.area) * joint_shear_deformation(k);
    return detail::joint_step(p_, tan_phi_, k.area, k.n, joint_normal_stretch(k), trial, state.broken());
  }

  JointProperties p_;
  double tan_phi_;
};

// Unloading-Reloading-Dilation joint (Eqs. 33-43), one evaluation per time step:
//   F^n  = kn^D (s - u_dl,prev) n                                  (Eq. 38, see the sign note below)
//   Fbar = ks^D (u^se_prev - u^s_prev + u^s), projected on the joint plane       (Eq. 39)
//   F^s  = Fbar limited by c A^D + F_c tan(phi) (c = 0 once broken)              (Eq. 42)
//   u^se = F^s / ks^D                                                            (Eq. 43)
//   u_res = (c A^D + F_c tan(phi)) / ks^D                                       (Eq. 40, see below)
//   u_dl = tan(psi) max(0, min(|u^s|, u_cs) - u_res)                            (Eqs. 36/41 corrected)
// Sign of the dilation: dilation pushes the joint walls apart, so for a given normal displacement it
// increases the compression; the effective normal stretch is s - u_dl. This is the physical reading of
// Eq. 35 (whose printed "+" depends on the paper's sign convention for u_dl). The tension cut-off uses
// the same effective stretch. u_res is the shear displacement at which sliding starts: the paper's
// tan(phi) F_c / ks^D once broken (or with c = 0); while intact the cohesion is included so that an intact,
// still elastic joint does not dilate. When the joint opens, it carries no shear force (u^se = 0, so
// shearing restarts from zero at re-contact) and the dilation is kept unchanged (no contact, no asperity
// riding). With psi = 0 and monotonic shear this law returns the same force as MohrCoulombJoint.
class URDJoint {
 public:
  explicit URDJoint(const JointProperties& p)
      : p_(p), tan_phi_(detail::tan_deg(p.friction_deg)), tan_psi_(detail::tan_deg(p.dilation_deg)) {
    detail::check_joint_properties(p);
  }

  const JointProperties& properties() const { return p_; }
  double tan_friction() const { return tan_phi_; }
  double tan_dilation() const { return tan_psi_; }

  JointResponse respond(const JointKinematics& k, const JointState& state) const {
    const Vec3 us = joint_shear_deformation(k);
    const detail::JointStep s = step(k, state, us);
    JointState next;
    next.flags = detail::joint_flags(s);
    next.us_total_prev = us;
    if (s.open) {
      next.us_elastic = Vec3::Zero();
      next.dilation = state.dilation;
    } else {
      const double ks_d = p_.ks * k.area;
      next.us_elastic = ks_d > 0 ? Vec3(s.fs / ks_d) : Vec3::Zero();
      const double cohesion = s.broken ? 0.0 : p_.cohesion;
      const double u_res = ks_d > 0 ? (cohesion * k.area + s.fc * tan_phi_) / ks_d : 0.0;
      const double reach = std::min(us.norm(), p_.dilation_limit);
      next.dilation = tan_psi_ * std::max(0.0, reach - u_res);
    }
    return {s.fn + s.fs, next, s.event};
  }

  // Elastic energy after respond(k, state): 1/2 kn^D (s - u_dl,prev)^2 + 1/2 |F^s|^2 / ks^D (zero when open).
  // With the history frozen its gradient with respect to du is the force in the elastic regime.
  double energy(const JointKinematics& k, const JointState& state) const {
    const Vec3 us = joint_shear_deformation(k);
    return detail::joint_energy(p_, k.area, joint_normal_stretch(k) - state.dilation, step(k, state, us));
  }

 private:
  detail::JointStep step(const JointKinematics& k, const JointState& state, const Vec3& us) const {
    Vec3 trial = (p_.ks * k.area) * (state.us_elastic - state.us_total_prev + us);
    trial -= trial.dot(k.n) * k.n;
    const double s_eff = joint_normal_stretch(k) - state.dilation;
    return detail::joint_step(p_, tan_phi_, k.area, k.n, s_eff, trial, state.broken());
  }

  JointProperties p_;
  double tan_phi_;
  double tan_psi_;
};

static_assert(JointLaw<MohrCoulombJoint>);
static_assert(JointLaw<URDJoint>);

}  // namespace dlsm
