// Constitutive laws of continuum bonds as small value types: a law sees the kinematics of one bond and
// its state, and returns the force and the new state. It has no access to storage; the bond loop in
// kernels.hpp is generic over the ContinuumLaw concept and is instantiated once per law type.
#pragma once

#include <concepts>
#include <cstdint>

#include "dlsm/core/types.hpp"
#include "dlsm/model/bonds.hpp"

namespace dlsm {

// Kinematics of a continuum bond (i -> j).
struct ContinuumKinematics {
  Vec3 du;      // u_j - u_i
  Vec3 n;       // reference unit direction i -> j (Eq. 3)
  double l;     // reference length
  Sym3 strain;  // mean of the two particles' local strains
};

struct BondResponse {
  Vec3 force;          // force on particle i from j (Eq. 6); particle j receives -force
  std::uint8_t state;  // BondState after this evaluation
};

// Normal deformation vector u^n (Eq. 4).
DLSM_INLINE Vec3 normal_deformation(const ContinuumKinematics& k) {
  return k.du.dot(k.n) * k.n;
}

// Multi-body shear deformation u^s (Eq. 5): [eps] n l minus its normal part. Rigid rotation has no strain.
DLSM_INLINE Vec3 shear_deformation(const ContinuumKinematics& k) {
  const Vec3 w = (k.strain * k.n) * k.l;
  return w - w.dot(k.n) * k.n;
}

template <class L>
concept ContinuumLaw = requires(const L& law, const ContinuumKinematics& k, std::uint8_t state) {
  { law.respond(k, state) } -> std::same_as<BondResponse>;
  { law.energy(k, state) } -> std::convertible_to<double>;
};

// The intact regime of a law that is linear there: F = kn (du.n) n + ks u^s while du.n < un_star and
// |u^s|^2 < us_star2. The block kernel evaluates such bonds as SIMD lanes and hands every bond that is
// not intact, or leaves the regime, to respond().
struct LinearRegime {
  double kn, ks, un_star, us_star2;
};

template <class L>
concept LinearWhileIntact = ContinuumLaw<L> && requires(const L& law) {
  { law.linear_regime() } -> std::same_as<LinearRegime>;
};

// Elasto-brittle spring (Eqs. 24-25). Breaks in tension when u^n.n >= un_star, in shear when
// |u^s| >= us_star. A broken bond keeps only a compressive normal force (u_n* set to zero, contact).
// With infinite thresholds it is the linear elastic DLSM spring.
struct ElastoBrittle {
  double kn = 0;
  double ks = 0;
  double un_star = kInf;
  double us_star = kInf;

  DLSM_INLINE BondResponse respond(const ContinuumKinematics& k, std::uint8_t state) const {
    const double stretch = k.du.dot(k.n);
    if (state != kIntact) {
      if (stretch >= 0.0) return {Vec3::Zero(), state};
      return {kn * stretch * k.n, state};
    }
    if (stretch >= un_star) return {Vec3::Zero(), kBrokenTension};
    const Vec3 us = shear_deformation(k);
    if (us_star < kInf && us.squaredNorm() >= us_star * us_star) {
      // Shear failure: the normal spring keeps compression only.
      return {stretch < 0.0 ? Vec3(kn * stretch * k.n) : Vec3::Zero(), kBrokenShear};
    }
    return {kn * stretch * k.n + ks * us, kIntact};
  }

  DLSM_INLINE LinearRegime linear_regime() const {
    return {kn, ks, un_star, us_star < kInf ? us_star * us_star : kInf};
  }

  // Elastic energy stored in the bond: 1/2 kn (u^n)^2 + 1/2 ks |u^s|^2 (only the compressive normal part
  // once broken).
  double energy(const ContinuumKinematics& k, std::uint8_t state) const {
    const double stretch = k.du.dot(k.n);
    if (state != kIntact) return stretch < 0.0 ? 0.5 * kn * stretch * stretch : 0.0;
    return 0.5 * kn * stretch * stretch + 0.5 * ks * shear_deformation(k).squaredNorm();
  }
};

static_assert(LinearWhileIntact<ElastoBrittle>);

}  // namespace dlsm
