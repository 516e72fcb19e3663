// Simplified Coulomb joint of the paper (Eqs. 29-32).
#pragma once

#include "dlsm/laws/joint.hpp"

namespace dlsm {

// F^n = kn^D u^n unless the tension cut-off is reached (then no force), F^s = ks^D u^s (total shear
// deformation) limited by c A^D + F_c tan(phi). Path independent except for the sticky broken flag, hence it
// cannot represent unloading after sliding (see URDJoint).
class MohrCoulombJoint {
 public:
  static constexpr std::string_view kName = "mohr_coulomb";
  static constexpr std::string_view kSummary =
      "Simplified Coulomb joint (Eqs. 29-32): linear springs, tension cut-off, Coulomb limit on the total "
      "shear deformation";
  using Params = CoulombParams;
  struct State : JointFlags {
    static constexpr auto fields() { return std::tuple{StateField{"flags", &State::flags}}; }
  };
  static const ParamTable<Params>& params() {
    static const ParamTable<Params> table = coulomb_param_table<Params>();
    return table;
  }

  explicit MohrCoulombJoint(const Params& p) : p_(p), tan_phi_(detail::tan_deg(p.friction_deg)) {
    check_params(params(), p, kName);
  }

  const Params& properties() const { return p_; }
  double tan_friction() const { return tan_phi_; }
  double stiffness() const { return p_.kn + p_.ks; }
  // A contact across this joint (issue 15) of representative area `area`: its stiffness and friction.
  ContactProperties contact(double area) const { return {p_.kn * area, p_.ks * area, tan_phi_}; }
  Vec3 deformation_for(const Vec3& n, const Vec3& t) const {
    return detail::linear_deformation_for(p_, n, t);
  }

  JointResponse<State> respond(const JointKinematics& k, const State& state) const {
    const detail::JointStep s = step(k, state);
    State next = state;
    next.flags = detail::joint_flags(s);
    return {s.fn + s.fs, next, s.event};
  }

  // Elastic energy stored in the bond after respond(k, state): 1/2 kn^D s^2 + 1/2 |F^s|^2 / ks^D (zero when
  // open). In the elastic regime its gradient with respect to du is the force.
  double energy(const JointKinematics& k, const State& state) const {
    return detail::joint_energy(p_, k.area, joint_normal_stretch(k), step(k, state));
  }

 private:
  detail::JointStep step(const JointKinematics& k, const State& state) const {
    const Vec3 trial = (p_.ks * k.area) * joint_shear_deformation(k);
    return detail::joint_step(p_, tan_phi_, k.area, k.n, joint_normal_stretch(k), trial, state.broken());
  }

  Params p_;
  double tan_phi_;
};

static_assert(JointLaw<MohrCoulombJoint>);

}  // namespace dlsm
