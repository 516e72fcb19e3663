// Barton-Bandis joint: hyperbolic normal closure (Bandis et al. 1983) and the JRC-JCS shear strength
// (Barton & Choubey 1977), with an incremental elastic-plastic shear spring as in URDJoint.
//
//   Bandis, S.C., Lumsden, A.C., Barton, N.R. (1983). Fundamentals of rock joint deformation. International
//     Journal of Rock Mechanics and Mining Sciences & Geomechanics Abstracts 20(6), 249-268.
//   Barton, N., Choubey, V. (1977). The shear strength of rock joints in theory and practice. Rock Mechanics
//     10(1-2), 1-54.
//
// Per unit area, with the closure u_n = -(du.n) (u_n > 0 closing; du.n > 0 is opening) and sigma_n >= 0 the
// compressive normal stress:
//
//   Normal (Bandis hyperbola, initial stiffness kni, maximum closure Vm):
//     sigma_n(u_n) = kni Vm u_n / (Vm - u_n)                          for 0 <= u_n <= u_c
//     k_n(u_n) = d sigma_n / d u_n = kni Vm^2 / (Vm - u_n)^2 = kni (1 + sigma_n / (kni Vm))^2
//   The hyperbola stiffens without bound as u_n -> Vm, and an explicit time step needs a bound of the
//   tangent: it is followed up to sigma_n = JCS (closure u_c = JCS Vm / (kni Vm + JCS)); beyond, the closure
//   continues linearly with the tangent there, k_max = kni (1 + JCS / (kni Vm))^2:
//     sigma_n(u_n) = JCS + k_max (u_n - u_c)                          for u_n > u_c
//   so k_n <= k_max everywhere, and stiffness() = k_max + ks bounds the tangent for the time step. Loading
//   and unloading follow the same curve (no normal hysteresis). No tension: u_n < 0 is open (no force at
//   all).
//
//   Shear strength (Barton), the mobilised friction angle capped at friction_cap (Barton recommends that the
//   total angle not exceed about 70 degrees at low sigma_n, where log10(JCS / sigma_n) grows without bound):
//     phi_mob = min(phi_r + JRC max(0, log10(JCS / sigma_n)), friction_cap)    (degrees)
//     tau_p   = sigma_n tan(phi_mob),   tau_p = 0 when sigma_n = 0 (no contact, no cohesion)
//   For sigma_n > JCS the roughness term would turn negative: the asperities are crushed and the angle is
//   phi_r. The cap bounds the total angle (a cap below phi_r caps the residual angle too).
//
//   Shear (incremental elastic-plastic, as URDJoint, without dilation): with u^s the shear deformation,
//     Fbar = ks A (u^se_prev - u^s_prev + u^s), projected on the joint plane
//     F^s  = Fbar                           if |Fbar| <= tau_p A
//          = Fbar tau_p A / |Fbar|          otherwise (sliding)
//     u^se = F^s / (ks A)                   (elastic shear deformation, the history)
//   so unloading and reloading after sliding are elastic with ks, and the strength follows sigma_n.
//
// Force on i: F = -sigma_n(u_n) A n + F^s. Energy (zero when open):
//     E = A W(u_n) + |F^s|^2 / (2 ks A),  W(u_n) = int_0^u_n sigma_n du
//     W(u_n) = kni Vm^2 (-ln(1 - u_n / Vm) - u_n / Vm)                            for u_n <= u_c
//     W(u_n) = W(u_c) + JCS (u_n - u_c) + k_max (u_n - u_c)^2 / 2                 beyond
//   so that F = -dE/d(u_i) = dE/d(du) in the elastic regime.
// In-situ pre-deformation for a traction t on normal n: the closure of the hyperbola (or of its linear
// continuation) that carries the compressive part -t.n, plus t_shear / ks; a tensile normal traction cannot
// be carried and gets no normal pre-deformation.
//
// Flags: "open" when du.n > 0 (no contact); "sliding" when the strength is reached in this evaluation. The
// law has no cohesion and no tensile strength to lose, so it never breaks (no "broken" flag, no events), as
// every joint law without them (laws/joint.hpp).
#pragma once

#include "dlsm/laws/joint.hpp"

namespace dlsm {

class BartonBandisJoint {
 public:
  static constexpr std::string_view kName = "barton_bandis";
  static constexpr std::string_view kSummary =
      "Barton-Bandis joint (Bandis et al. 1983, Barton & Choubey 1977): hyperbolic normal closure, shear "
      "strength sigma_n tan(phi_r + JRC log10(JCS / sigma_n)), incremental elastic-plastic shear";
  struct Params {
    double jrc = 0;                    // joint roughness coefficient JRC, 0-20
    double jcs = 0;                    // joint wall compressive strength JCS, Pa
    double residual_friction_deg = 0;  // phi_r, degrees
    double kni = 0;                    // initial normal stiffness, Pa/m
    double vm = 0;                     // maximum closure, m
    double ks = 0;                     // shear stiffness, Pa/m
    double friction_cap_deg = 70;      // largest mobilised friction angle, degrees
  };
  struct State : JointFlags {
    Vec3 us_elastic = Vec3::Zero();     // elastic shear deformation u^se of the previous evaluation
    Vec3 us_total_prev = Vec3::Zero();  // total shear deformation u^s of the previous evaluation
    static constexpr auto fields() {
      return std::tuple{StateField{"flags", &State::flags}, StateField{"us_elastic", &State::us_elastic},
                        StateField{"us_prev", &State::us_total_prev}};
    }
  };
  static const ParamTable<Params>& params() {
    static const ParamTable<Params> table{
        {"jrc", &Params::jrc, std::nullopt, in_range(0.0, 20.0, false, false), "",
         "joint roughness coefficient", "JRC (Barton & Choubey 1977)"},
        {"jcs", &Params::jcs, std::nullopt, positive(), "Pa", "joint wall compressive strength",
         "JCS; the normal closure continues linearly beyond sigma_n = JCS"},
        {"residual_friction", &Params::residual_friction_deg, std::nullopt, in_range(0.0, 90.0, false, true),
         "degrees", "residual friction angle", "phi_r"},
        {"kni", &Params::kni, std::nullopt, positive(), "Pa/m", "initial normal stiffness",
         "Bandis hyperbola: sigma_n = kni Vm u_n / (Vm - u_n)"},
        {"vm", &Params::vm, std::nullopt, positive(), "m", "maximum closure", "Vm of the Bandis hyperbola"},
        {"ks", &Params::ks, std::nullopt, positive(), "Pa/m", "joint shear stiffness", "a bond gets ks A^D"},
        {"friction_cap", &Params::friction_cap_deg, 70.0, in_range(0.0, 90.0, true, true), "degrees",
         "largest mobilised friction angle",
         "phi_r + JRC log10(JCS / sigma_n) is capped here (Barton: about 70 at low sigma_n)"}};
    return table;
  }

  explicit BartonBandisJoint(const Params& p) : p_(p) {
    check_params(params(), p, kName);
    const double kv = p_.kni * p_.vm;  // kni Vm, Pa
    u_cap_ = p_.jcs * p_.vm / (kv + p_.jcs);
    kn_max_ = p_.kni * (1 + p_.jcs / kv) * (1 + p_.jcs / kv);
    w_cap_ = hyperbola_energy(u_cap_);
  }

  const Params& properties() const { return p_; }
  // Tangent normal stiffness at sigma_n = JCS: the largest the law reaches, Pa/m.
  double max_normal_stiffness() const { return kn_max_; }
  // Closure at which sigma_n reaches JCS (the end of the hyperbola), m.
  double cap_closure() const { return u_cap_; }
  double stiffness() const { return kn_max_ + p_.ks; }
  // A contact across this joint (issue 15) of representative area `area`: the initial normal stiffness (a
  // new contact starts unclosed), ks and the residual friction (the asperities of the walls it meets are not
  // the ones it was matched with).
  ContactProperties contact(double area) const {
    return {p_.kni * area, p_.ks * area, detail::tan_deg(p_.residual_friction_deg)};
  }

  // Compressive normal stress at closure un (Pa; 0 when open), its tangent (Pa/m) and the closure that
  // carries a compressive stress sigma (the inverse).
  double normal_stress(double un) const {
    if (!(un > 0)) return 0.0;
    if (un <= u_cap_) return p_.kni * p_.vm * un / (p_.vm - un);
    return p_.jcs + kn_max_ * (un - u_cap_);
  }
  double normal_tangent(double un) const {
    if (un < 0) return 0.0;
    if (un > u_cap_) return kn_max_;
    const double r = p_.vm / (p_.vm - un);
    return p_.kni * r * r;
  }
  double closure_for(double sigma) const {
    if (!(sigma > 0)) return 0.0;
    if (sigma <= p_.jcs) return sigma * p_.vm / (p_.kni * p_.vm + sigma);
    return u_cap_ + (sigma - p_.jcs) / kn_max_;
  }
  // Work per unit area of the normal stress from 0 to closure un, J/m^2.
  double normal_energy(double un) const {
    if (!(un > 0)) return 0.0;
    if (un <= u_cap_) return hyperbola_energy(un);
    const double e = un - u_cap_;
    return w_cap_ + p_.jcs * e + 0.5 * kn_max_ * e * e;
  }
  // Mobilised friction angle (degrees) and peak shear strength (Pa) at compressive normal stress sigma.
  double mobilised_friction(double sigma) const {
    const double roughness =
        sigma > 0 ? p_.jrc * std::max(0.0, std::log10(p_.jcs / sigma)) : (p_.jrc > 0 ? kInf : 0.0);
    return std::min(p_.residual_friction_deg + roughness, p_.friction_cap_deg);
  }
  double shear_strength(double sigma) const {
    return sigma > 0 ? sigma * detail::tan_deg(mobilised_friction(sigma)) : 0.0;
  }

  Vec3 deformation_for(const Vec3& n, const Vec3& t) const {
    const double snn = t.dot(n);
    return -closure_for(-snn) * n + (t - snn * n) / p_.ks;
  }

  JointResponse<State> respond(const JointKinematics& k, const State& state) const {
    const Vec3 us = joint_shear_deformation(k);
    const Step s = step(k, state, us);
    State next;
    next.flags = static_cast<std::uint8_t>((s.broken ? kJointBroken : 0) | (s.sliding ? kJointSliding : 0) |
                                           (s.open ? kJointOpen : 0));
    next.us_total_prev = us;
    // Open: no shear force, so shearing restarts from zero at re-contact.
    next.us_elastic = s.open ? Vec3::Zero() : Vec3(s.fs / (p_.ks * k.area));
    return {s.fn + s.fs, next, s.event};
  }

  // Elastic energy after respond(k, state): A W(u_n) + |F^s|^2 / (2 ks A), zero when open. With the history
  // frozen its gradient with respect to du is the force in the elastic regime.
  double energy(const JointKinematics& k, const State& state) const {
    const Step s = step(k, state, joint_shear_deformation(k));
    if (s.open) return 0.0;
    return k.area * normal_energy(-joint_normal_stretch(k)) + 0.5 * s.fs.squaredNorm() / (p_.ks * k.area);
  }

 private:
  struct Step {
    Vec3 fn = Vec3::Zero();
    Vec3 fs = Vec3::Zero();
    bool broken = false, open = false, sliding = false;
    std::uint8_t event = kJointNoEvent;
  };

  Step step(const JointKinematics& k, const State& state, const Vec3& us) const {
    Step r;
    r.broken = state.broken();
    const double stretch = joint_normal_stretch(k);
    if (stretch > 0) {  // no contact: no force (no tensile strength)
      r.open = true;
      return r;
    }
    const double sigma = normal_stress(-stretch);
    r.fn = (-sigma * k.area) * k.n;
    Vec3 trial = (p_.ks * k.area) * (state.us_elastic - state.us_total_prev + us);
    trial -= trial.dot(k.n) * k.n;
    const double limit = shear_strength(sigma) * k.area;
    const double t = trial.norm();
    if (t > limit) {
      r.sliding = true;
      r.fs = trial * (limit / t);
    } else {
      r.fs = trial;
    }
    return r;
  }

  // kni Vm^2 (-ln(1 - x) - x), x = un / Vm: the series sum_{k>=2} x^k / k for small x, where the closed
  // form would lose digits to cancellation.
  double hyperbola_energy(double un) const {
    const double x = un / p_.vm;
    double w = 0;
    if (x < 0.1) {
      double xk = x * x;
      for (int j = 2; j < 40; ++j) {
        const double term = xk / j;
        w += term;
        if (term <= 1e-17 * w) break;
        xk *= x;
      }
    } else {
      w = -std::log1p(-x) - x;
    }
    return p_.kni * p_.vm * p_.vm * w;
  }

  Params p_;
  double u_cap_ = 0;   // closure at sigma_n = JCS
  double kn_max_ = 0;  // tangent there: the largest normal stiffness
  double w_cap_ = 0;   // W(u_cap_)
};

static_assert(JointLaw<BartonBandisJoint>);

}  // namespace dlsm
