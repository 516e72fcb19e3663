// Unloading-Reloading-Dilation joint of the paper (Eqs. 33-43).
#pragma once

#include "dlsm/laws/joint.hpp"

namespace dlsm {

// One evaluation per time step:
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
  static constexpr std::string_view kName = "urd";
  static constexpr std::string_view kSummary =
      "Unloading-reloading-dilation joint (Eqs. 33-43): incremental Coulomb shear spring, dilation "
      "tan(psi) beyond the elastic shear displacement";
  struct Params : CoulombParams {
    double dilation_deg = 0;       // psi, degrees
    double dilation_limit = kInf;  // u_dl^cs, m: |u^s| beyond which dilation stops growing
  };
  struct State : JointFlags {
    Vec3 us_elastic = Vec3::Zero();     // elastic shear deformation u^se of the previous step (Eq. 43)
    Vec3 us_total_prev = Vec3::Zero();  // total shear deformation u^s of the previous step (Eq. 39)
    double dilation = 0;                // dilational normal deformation u_dl^n of the previous step
    static constexpr auto fields() {
      return std::tuple{StateField{"flags", &State::flags}, StateField{"us_elastic", &State::us_elastic},
                        StateField{"us_prev", &State::us_total_prev},
                        StateField{"dilation", &State::dilation}};
    }
  };
  static const ParamTable<Params>& params() {
    static const ParamTable<Params> table = [] {
      auto t = coulomb_param_table<Params>();
      t.push_back({"dilation", &Params::dilation_deg, 0.0, in_range(0.0, 90.0, false, true), "degrees",
                   "dilation angle", "psi"});
      t.push_back({"dilation_limit", &Params::dilation_limit, kInf, positive_or_infinite(), "m",
                   "shear deformation at which dilation stops", "u_cs: dilation stops growing beyond it"});
      return t;
    }();
    return table;
  }

  explicit URDJoint(const Params& p)
      : p_(p), tan_phi_(detail::tan_deg(p.friction_deg)), tan_psi_(detail::tan_deg(p.dilation_deg)) {
    check_params(params(), p, kName);
  }

  const Params& properties() const { return p_; }
  double tan_friction() const { return tan_phi_; }
  double tan_dilation() const { return tan_psi_; }
  double stiffness() const { return p_.kn + p_.ks; }
  // A contact across this joint (issue 15) of representative area `area`: its stiffness and friction.
  ContactProperties contact(double area) const { return {p_.kn * area, p_.ks * area, tan_phi_}; }
  Vec3 deformation_for(const Vec3& n, const Vec3& t) const {
    return detail::linear_deformation_for(p_, n, t);
  }

  JointResponse<State> respond(const JointKinematics& k, const State& state) const {
    const Vec3 us = joint_shear_deformation(k);
    const detail::JointStep s = step(k, state, us);
    State next;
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
  double energy(const JointKinematics& k, const State& state) const {
    const Vec3 us = joint_shear_deformation(k);
    return detail::joint_energy(p_, k.area, joint_normal_stretch(k) - state.dilation, step(k, state, us));
  }

 private:
  detail::JointStep step(const JointKinematics& k, const State& state, const Vec3& us) const {
    Vec3 trial = (p_.ks * k.area) * (state.us_elastic - state.us_total_prev + us);
    trial -= trial.dot(k.n) * k.n;
    const double s_eff = joint_normal_stretch(k) - state.dilation;
    return detail::joint_step(p_, tan_phi_, k.area, k.n, s_eff, trial, state.broken());
  }

  Params p_;
  double tan_phi_;
  double tan_psi_;
};

static_assert(JointLaw<URDJoint>);

}  // namespace dlsm
