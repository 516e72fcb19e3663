// Unit table of the joint bond laws: the simplified Coulomb joint (Eqs. 29-32) and the
// Unloading-Reloading-Dilation joint (Eqs. 33-43). Loading, tension cut-off, Coulomb limit, loss of
// cohesion, unloading/reloading, dilation, URD == MC for psi = 0, antisymmetry i <-> j, and
// force = dE/d(du) by central finite differences.
#include "dlsm/physics/joint_laws.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace dlsm {
namespace {

// A tilted joint normal and a unit vector in the joint plane (exact: 1/3 (1,2,2) . 1/3 (2,-2,1) = 0).
const Vec3 kN = Vec3(1, 2, 2) / 3.0;
const Vec3 kT = Vec3(2, -2, 1) / 3.0;
const Vec3 kT2 = kN.cross(kT);

// kn^D = 8 * 0.5 = 4, ks^D = 4 * 0.5 = 2, sigma_t A^D = 1 (cut-off at s = 0.25), c A^D = 0.5.
constexpr double kArea = 0.5;
constexpr double kKnD = 4.0;
constexpr double kKsD = 2.0;
JointProperties base_props() {
  JointProperties p;
  p.kn = 8.0;
  p.ks = 4.0;
  p.tensile_strength = 2.0;
  p.cohesion = 1.0;
  p.friction_deg = 30.0;
  return p;
}
const double kTan30 = std::tan(std::numbers::pi / 6.0);

JointKinematics kin(double s, Vec3 us, Vec3 n = kN) {
  return {s * n + us, n, kArea};
}

JointState broken_state() {
  JointState st;
  st.flags = kJointBroken;
  return st;
}

TEST(MohrCoulombJoint, ElasticTableNormalAndShear) {
  const MohrCoulombJoint law(base_props());
  struct Row {
    double s;  // normal stretch du.n
    Vec3 us;   // shear deformation (in the joint plane)
  };
  // All rows are within the tension cut-off (s < 0.25) and the Coulomb limit
  // (ks^D |u^s| < 0.5 + F_c tan 30).
  const Row rows[] = {
      {0.0, Vec3::Zero()},           // at rest
      {0.1, Vec3::Zero()},           // tension below cut-off: attractive force on i (along +n)
      {-0.3, Vec3::Zero()},          // compression: repulsive (along -n)
      {0.0, 0.2 * kT},               // pure shear below the cohesion (0.4 < 0.5)
      {-0.5, 0.3 * kT - 0.2 * kT2},  // shear under compression: 2 * 0.36 = 0.72 < 0.5 + 2 tan 30
      {0.2, 0.1 * kT2},              // shear in tension: F_c = 0, 0.2 < c A^D = 0.5
  };
  for (const auto& r : rows) {
    const auto res = law.respond(kin(r.s, r.us), JointState{});
    const Vec3 expected = kKnD * r.s * kN + kKsD * r.us;
    // Exact up to rounding of O(1) numbers.
    EXPECT_NEAR((res.force - expected).norm(), 0.0, 1e-12) << res.force.transpose();
    EXPECT_EQ(res.event, kJointNoEvent);
    EXPECT_EQ(res.state.flags, 0);
  }
}

TEST(MohrCoulombJoint, TensionCutOffAtExactThresholdThenFrictionOnly) {
  const MohrCoulombJoint law(base_props());
  // Axis-aligned joint so that du.n is exact (the tilted kN is unit only up to rounding).
  const Vec3 n = Vec3::UnitZ(), t = Vec3::UnitX();
  // Just below the cut-off kn^D s = 4 s < sigma_t A^D = 1: intact, tensile force 4 s.
  const double below = 0.25 * (1 - 1e-12);
  const auto b = law.respond(kin(below, 0.1 * t, n), JointState{});
  EXPECT_EQ(b.event, kJointNoEvent);
  EXPECT_EQ(b.state.flags, 0);
  EXPECT_NEAR((b.force - (kKnD * below * n + 0.2 * t)).norm(), 0.0, 1e-12);  // rounding of O(1) numbers
  // At the exact threshold (4 * 0.25 == 1 exactly in binary): breaks in tension, no force.
  const auto at = law.respond(kin(0.25, 0.1 * t, n), JointState{});
  EXPECT_EQ(at.event, kJointBrokeTension);
  EXPECT_TRUE(at.state.broken());
  EXPECT_TRUE(at.state.open());
  EXPECT_EQ(at.force.norm(), 0.0);
  // Broken, any tension: open, zero force (sigma_t = 0), no new event.
  const auto o = law.respond(kin(0.01, 0.1 * t, n), at.state);
  EXPECT_EQ(o.event, kJointNoEvent);
  EXPECT_TRUE(o.state.open());
  EXPECT_EQ(o.force.norm(), 0.0);
  // Broken, compressed again: normal contact force, shear limited by friction only (c = 0):
  // F_c = 4 * 0.5 = 2, trial 2 * 0.6 = 1.2 > 2 tan 30 = 1.155 although it is below c A^D + F_c tan 30.
  const auto c = law.respond(kin(-0.5, 0.6 * t, n), o.state);
  EXPECT_EQ(c.event, kJointNoEvent);
  EXPECT_TRUE(c.state.broken());
  EXPECT_FALSE(c.state.open());
  EXPECT_TRUE(c.state.sliding());
  EXPECT_NEAR((c.force - (-2.0 * n + 2.0 * kTan30 * t)).norm(), 0.0, 1e-12);  // rounding only
  // Broken, compressed, small shear (1.0 < 1.155): elastic stick.
  const auto e = law.respond(kin(-0.5, 0.5 * t, n), o.state);
  EXPECT_FALSE(e.state.sliding());
  EXPECT_NEAR((e.force - (-2.0 * n + 1.0 * t)).norm(), 0.0, 1e-12);
}

TEST(MohrCoulombJoint, ZeroTensileStrengthDoesNotBreakAtRest) {
  JointProperties p = base_props();
  p.tensile_strength = 0.0;
  const MohrCoulombJoint law(p);
  // s = 0 exactly: 0 >= 0 would trip the cut-off; only a positive stretch opens the joint.
  const auto rest = law.respond(kin(0.0, 0.2 * kT), JointState{});
  EXPECT_EQ(rest.event, kJointNoEvent);
  EXPECT_EQ(rest.state.flags, 0);
  EXPECT_NEAR((rest.force - 0.4 * kT).norm(), 0.0, 1e-12);  // cohesion carries the shear, rounding only
  const auto open = law.respond(kin(1e-9, Vec3::Zero()), JointState{});
  EXPECT_EQ(open.event, kJointBrokeTension);
  EXPECT_EQ(open.force.norm(), 0.0);
}

TEST(MohrCoulombJoint, CoulombLimitWithCohesionAndSlidingForce) {
  const MohrCoulombJoint law(base_props());
  // s = -0.5: F_c = 2. Limit c A^D + F_c tan 30 = 0.5 + 1.1547 = 1.6547 -> |u^s| = 0.82735.
  const double limit = 0.5 + 2.0 * kTan30;
  const Vec3 dir = (0.6 * kT + 0.8 * kT2);  // unit, in the plane
  const double u_lim = limit / kKsD;
  const auto below = law.respond(kin(-0.5, (u_lim * (1 - 1e-9)) * dir), JointState{});
  EXPECT_EQ(below.event, kJointNoEvent);
  EXPECT_FALSE(below.state.sliding());
  // 1e-9 relative below the limit: the force is ks^D u^s, rounding only.
  EXPECT_NEAR((below.force - (-2.0 * kN + kKsD * u_lim * (1 - 1e-9) * dir)).norm(), 0.0, 1e-12);

  const auto above = law.respond(kin(-0.5, (u_lim * (1 + 1e-9)) * dir), JointState{});
  EXPECT_EQ(above.event, kJointBrokeShear);
  EXPECT_TRUE(above.state.broken());
  EXPECT_TRUE(above.state.sliding());
  EXPECT_FALSE(above.state.open());
  // Cohesion is lost at once: the shear force is F_c tan(phi) along u^s, the normal force unchanged.
  const Vec3 fs = above.force - above.force.dot(kN) * kN;
  EXPECT_NEAR(above.force.dot(kN), -2.0, 1e-12);
  EXPECT_NEAR(fs.norm(), 2.0 * kTan30, 1e-12);
  EXPECT_NEAR((fs.normalized() - dir).norm(), 0.0, 1e-12);
}

TEST(MohrCoulombJoint, CohesionLostAfterShearFailure) {
  const MohrCoulombJoint law(base_props());
  // Same kinematics, intact vs broken: 2 * 0.7 = 1.4 is below 0.5 + 2 tan 30 but above 2 tan 30.
  const JointKinematics k = kin(-0.5, 0.7 * kT);
  const auto intact = law.respond(k, JointState{});
  EXPECT_EQ(intact.state.flags, 0);
  EXPECT_NEAR((intact.force - (-2.0 * kN + 1.4 * kT)).norm(), 0.0, 1e-12);
  const auto broken = law.respond(k, broken_state());
  EXPECT_EQ(broken.event, kJointNoEvent);
  EXPECT_TRUE(broken.state.sliding());
  EXPECT_NEAR((broken.force - (-2.0 * kN + 2.0 * kTan30 * kT)).norm(), 0.0, 1e-12);
  // Broken at zero normal force: no shear resistance at all.
  EXPECT_NEAR(law.respond(kin(0.0, 0.3 * kT), broken_state()).force.norm(), 0.0, 1e-15);
}

TEST(MohrCoulombJoint, ShearFailureInTensionOpensTheJoint) {
  const MohrCoulombJoint law(base_props());
  // s = 0.1 < 0.25 carries tension while intact; shear 2 * 0.3 = 0.6 > c A^D = 0.5 breaks it, and a
  // broken joint carries no tension: everything drops to zero.
  const auto r = law.respond(kin(0.1, 0.3 * kT), JointState{});
  EXPECT_EQ(r.event, kJointBrokeShear);
  EXPECT_TRUE(r.state.broken());
  EXPECT_TRUE(r.state.open());
  EXPECT_EQ(r.force.norm(), 0.0);
}

TEST(JointProperties, InvalidPropertiesThrow) {
  auto bad = [](auto edit) {
    JointProperties p = base_props();
    edit(p);
    return p;
  };
  EXPECT_THROW(MohrCoulombJoint(bad([](JointProperties& p) { p.kn = 0; })), std::invalid_argument);
  EXPECT_THROW(URDJoint(bad([](JointProperties& p) { p.ks = -1; })), std::invalid_argument);
  EXPECT_THROW(URDJoint(bad([](JointProperties& p) { p.friction_deg = 90; })), std::invalid_argument);
  EXPECT_THROW(URDJoint(bad([](JointProperties& p) { p.dilation_deg = -1; })), std::invalid_argument);
  EXPECT_THROW(URDJoint(bad([](JointProperties& p) { p.cohesion = -1; })), std::invalid_argument);
  EXPECT_NO_THROW(URDJoint{base_props()});
}

// Reference 1D elastic-perfectly-plastic spring (return mapping) for the URD shear path.
struct Plastic1D {
  double k, limit, plastic = 0;
  bool slid = false;
  double step(double u) {
    double f = k * (u - plastic);
    slid = std::abs(f) > limit;
    if (slid) {
      f = std::copysign(limit, f);
      plastic = u - f / k;
    }
    return f;
  }
};

TEST(URDJoint, UnloadingReloadingAndReverseSliding) {
  JointProperties p = base_props();
  p.cohesion = 0.0;  // residual friction only, so the slip limit is F_c tan(phi) from the start
  const URDJoint urd(p);
  const MohrCoulombJoint mc(p);
  const double s = -0.5;                                          // F_c = 2
  const double limit = 2.0 * kTan30;                              // 1.1547, reached at |u^s| = 0.57735
  std::vector<double> path;                                       // shear displacement along kT
  for (int i = 0; i <= 20; ++i) path.push_back(0.05 * i);         // load to 1.0 (sliding beyond 0.577)
  for (int i = 1; i <= 40; ++i) path.push_back(1.0 - 0.05 * i);   // unload, reverse, slide back to -1.0
  for (int i = 1; i <= 24; ++i) path.push_back(-1.0 + 0.05 * i);  // reload to 0.2, slide forward again

  Plastic1D ref{kKsD, limit};
  JointState st;
  double prev_u = 0, prev_f = 0;
  bool saw_unloading = false, saw_reverse = false, saw_reload_slide = false;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const double u = path[i];
    const auto r = urd.respond(kin(s, u * kT), st);
    const double f = r.force.dot(kT);
    const double f_ref = ref.step(u);
    // The URD shear force is the 1D return mapping exactly up to rounding of O(1) numbers.
    EXPECT_NEAR(f, f_ref, 1e-12) << "step " << i << " u " << u;
    EXPECT_NEAR(r.force.dot(kN), -2.0, 1e-12);
    EXPECT_EQ(r.state.sliding(), ref.slid) << "step " << i;
    // No jump: the force never changes by more than ks^D |du| in one step (slope ks^D at most).
    if (i > 0) {
      EXPECT_LE(std::abs(f - prev_f), kKsD * std::abs(u - prev_u) + 1e-12);
    }
    if (i == 22) {  // u = 0.9 after sliding to 1.0: unloading with slope ks^D, MC stays at the limit
      saw_unloading = true;
      EXPECT_NEAR(f, limit - kKsD * 0.1, 1e-12);
      EXPECT_FALSE(r.state.sliding());
      EXPECT_NEAR(mc.respond(kin(s, u * kT), JointState{}).force.dot(kT), limit, 1e-12);
    }
    if (u < -0.3 && i < 61 && i > 20) {  // beyond 1.0 - 2 * 0.577 = -0.155: reverse sliding at -F_c tan(phi)
      saw_reverse = true;
      EXPECT_NEAR(f, -limit, 1e-12);
      EXPECT_TRUE(r.state.sliding());
    }
    if (i == path.size() - 1) {  // reloaded from -1.0 to 0.2: sliding forward again at +F_c tan(phi)
      saw_reload_slide = true;
      EXPECT_NEAR(f, limit, 1e-12);
      EXPECT_TRUE(r.state.sliding());
    }
    // u^se = F^s / ks^D (Eq. 43) and the total shear is remembered.
    EXPECT_NEAR((r.state.us_elastic - (f / kKsD) * kT).norm(), 0.0, 1e-12);
    EXPECT_NEAR((r.state.us_total_prev - u * kT).norm(), 0.0, 1e-15);
    st = r.state;
    prev_u = u;
    prev_f = f;
  }
  EXPECT_TRUE(saw_unloading && saw_reverse && saw_reload_slide);
}

TEST(URDJoint, SlidingFlagFollowsTheLimit) {
  JointProperties p = base_props();
  p.cohesion = 0.0;
  const URDJoint urd(p);
  JointState st = broken_state();
  // Elastic trial 2 * 0.5 = 1.0 < 1.1547: stick. Then 2 * 0.7 = 1.4 > 1.1547: slide. Then back by 0.1:
  // 1.1547 - 0.2 = 0.9547: stick again.
  auto r1 = urd.respond(kin(-0.5, 0.5 * kT), st);
  EXPECT_FALSE(r1.state.sliding());
  auto r2 = urd.respond(kin(-0.5, 0.7 * kT), r1.state);
  EXPECT_TRUE(r2.state.sliding());
  auto r3 = urd.respond(kin(-0.5, 0.6 * kT), r2.state);
  EXPECT_FALSE(r3.state.sliding());
  EXPECT_NEAR(r3.force.dot(kT), 2.0 * kTan30 - 0.2, 1e-12);  // rounding only
}

// knD = ksD = 1, tan(phi) = 1, tan(psi) = 0.5, u_cs = 2.
JointProperties dilation_props() {
  JointProperties p;
  p.kn = 2.0;
  p.ks = 2.0;
  p.friction_deg = 45.0;
  p.dilation_deg = std::atan(0.5) * 180.0 / std::numbers::pi;
  p.dilation_limit = 2.0;
  return p;
}

TEST(URDJoint, DilationTablePerStep) {
  const URDJoint law(dilation_props());
  struct Row {
    double dilation_prev, s, u;  // history, normal stretch, |u^s|
    double fc, dilation;         // expected compressive normal force and new dilation
  };
  // F_c = kn^D (dilation_prev - s); u_res = tan(phi) F_c / ks^D = F_c;
  // dilation = tan(psi) max(0, min(u, u_cs) - u_res).
  const Row rows[] = {
      {0.0, -1.0, 0.5, 1.0, 0.0},   // below u_res: no dilation
      {0.0, -1.0, 1.0, 1.0, 0.0},   // at u_res
      {0.0, -1.0, 1.5, 1.0, 0.25},  // growing: 0.5 (1.5 - 1)
      {0.0, -1.0, 3.0, 1.0, 0.5},   // beyond u_cs: 0.5 (2 - 1)
      {0.0, -1.0, 5.0, 1.0, 0.5},   // further: no more growth
      {0.2, -1.0, 1.5, 1.2, 0.15},  // the previous dilation raises F_c (Eq. 38): 0.5 (1.5 - 1.2)
      {0.2, -1.0, 3.0, 1.2, 0.4},   // 0.5 (2 - 1.2)
      {0.5, -0.2, 1.0, 0.7, 0.15},  // dilation closes a joint that would be nearly open: 0.5 (1 - 0.7)
  };
  for (const auto& r : rows) {
    JointState st = broken_state();
    st.dilation = r.dilation_prev;
    st.us_total_prev = r.u * kT;
    st.us_elastic = 2.0 * r.u * kT;  // trial 2u > F_c: sliding, so |F^s| = F_c tan(phi)
    const auto res = law.respond(kin(r.s, r.u * kT), st);
    // tan(45 deg) and tan(atan(0.5)) are exact to ~1 ulp: 1e-12 on O(1) numbers.
    EXPECT_NEAR(-res.force.dot(kN), r.fc, 1e-12) << r.u;
    EXPECT_NEAR(res.state.dilation, r.dilation, 1e-12) << r.u;
    EXPECT_TRUE(res.state.sliding());
    EXPECT_NEAR(res.force.dot(kT), r.fc, 1e-12);
  }
}

TEST(URDJoint, DilationGrowsBeyondResidualAndStopsAtLimit) {
  const URDJoint law(dilation_props());
  const URDJoint flat([] {
    JointProperties p = dilation_props();
    p.dilation_deg = 0;
    return p;
  }());
  // Constrained normal displacement s = -1 (F_c = 1 without dilation), shear ramp to 4 along kT.
  const double s = -1.0;
  JointState st, st0;
  double prev_dilation = 0;
  for (int i = 1; i <= 400; ++i) {
    const double u = 0.01 * i;
    const auto r = law.respond(kin(s, u * kT), st);
    const auto r0 = flat.respond(kin(s, u * kT), st0);
    const double fc = -r.force.dot(kN);
    // Eq. 38: normal force with the previous step's dilation; Eqs. 40/36 with this step's F_c.
    EXPECT_NEAR(fc, 1.0 + st.dilation, 1e-12);
    const double expected = 0.5 * std::max(0.0, std::min(u, 2.0) - fc);
    EXPECT_NEAR(r.state.dilation, expected, 1e-12) << u;
    if (u < 1.0 - 1e-9) {  // below u_res = 1: no dilation at all (at u = 1: rounding)
      EXPECT_EQ(r.state.dilation, 0.0) << u;
    }
    if (u > 1.0 && u <= 2.0) {  // grows while shearing
      EXPECT_GE(r.state.dilation, prev_dilation) << u;
    }
    // Dilation increases the compression compared with psi = 0 (physical sign of Eq. 35).
    EXPECT_GE(fc, -r0.force.dot(kN) - 1e-15);
    prev_dilation = r.state.dilation;
    st = r.state;
    st0 = r0.state;
  }
  // Beyond u_cs the dilation converges to the fixed point d = 0.5 (2 - (1 + d)) = 1/3 and stops
  // growing; 200 steps of a contraction by 0.5 leave rounding only.
  EXPECT_NEAR(st.dilation, 1.0 / 3.0, 1e-12);
  const auto more = law.respond(kin(s, 10.0 * kT), st);
  EXPECT_NEAR(more.state.dilation, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(-more.force.dot(kN), 4.0 / 3.0, 1e-12);
}

TEST(URDJoint, OpeningDropsShearAndKeepsDilation) {
  const URDJoint law(dilation_props());
  JointState st = broken_state();
  st.dilation = 0.3;
  st.us_elastic = 0.5 * kT;
  st.us_total_prev = 1.5 * kT;
  // s = 0.35 > dilation 0.3: effective stretch 0.05 > 0 on a broken joint -> open, no force.
  const auto open = law.respond(kin(0.35, 1.6 * kT), st);
  EXPECT_EQ(open.force.norm(), 0.0);
  EXPECT_TRUE(open.state.open());
  EXPECT_EQ(open.state.dilation, 0.3);
  EXPECT_EQ(open.state.us_elastic.norm(), 0.0);
  // s = 0.25 < 0.3: still in contact thanks to the dilation, compressive force 0.05.
  const auto closed = law.respond(kin(0.25, 1.5 * kT), st);
  EXPECT_FALSE(closed.state.open());
  EXPECT_NEAR(closed.force.dot(kN), -0.05, 1e-12);
  // Re-contact after opening: the shear force restarts from zero (u^se = 0), 1 * 0.01 below the limit.
  const auto again = law.respond(kin(0.25, 1.61 * kT), open.state);
  EXPECT_NEAR(again.force.dot(kT), 0.01, 1e-12);
}

TEST(URDJoint, EqualsMohrCoulombForZeroDilationUnderMonotonicLoading) {
  const JointProperties p = base_props();  // with cohesion and tensile strength
  const URDJoint urd(p);
  const MohrCoulombJoint mc(p);
  const Vec3 dir = (0.6 * kT - 0.8 * kT2);
  struct Step {
    double s, u;
  };
  std::vector<Step> path;
  // Path 1: compress to s = -0.5 at zero shear, then shear monotonically to 2 (breaks in shear near 0.83).
  for (int i = 0; i <= 10; ++i) path.push_back({-0.05 * i, 0.0});
  for (int i = 1; i <= 40; ++i) path.push_back({-0.5, 0.05 * i});
  // Path 2 (continued): keep shearing while the compression decreases to s = -0.1, then increases to -0.8
  // with shear increments (0.5 -> trial +1.0 per step) that outgrow the rising limit (+0.046 per step), so
  // the joint slides throughout: still monotonic, the case where the paper says URD(psi = 0) == MC.
  for (int i = 1; i <= 20; ++i) path.push_back({-0.5 + 0.02 * i, 2.0 + 0.05 * i});
  for (int i = 1; i <= 35; ++i) path.push_back({-0.1 - 0.02 * i, 3.0 + 0.5 * i});

  JointState su, sm;
  bool broke = false;
  for (const auto& st : path) {
    const JointKinematics k = kin(st.s, st.u * dir);
    const auto ru = urd.respond(k, su);
    const auto rm = mc.respond(k, sm);
    // The same force up to rounding: the URD trial accumulates u^se - u^s_prev + u^s, O(1) numbers.
    EXPECT_NEAR((ru.force - rm.force).norm(), 0.0, 1e-12) << st.s << " " << st.u;
    EXPECT_EQ(ru.event, rm.event);
    EXPECT_EQ(ru.state.flags, rm.state.flags);
    broke = broke || ru.event == kJointBrokeShear;
    su = ru.state;
    sm = rm.state;
  }
  EXPECT_TRUE(broke);
  EXPECT_TRUE(su.sliding());
}

// Kinematics and histories covering every regime (elastic, tension, open, sliding, broken).
struct Case {
  double s;
  Vec3 us;
  JointState state;
};
std::vector<Case> regime_cases() {
  JointState urd_hist = broken_state();
  urd_hist.us_elastic = 0.3 * kT + 0.1 * kT2;
  urd_hist.us_total_prev = 0.9 * kT - 0.2 * kT2;
  urd_hist.dilation = 0.05;
  return {
      {-0.3, 0.2 * kT + 0.1 * kT2, JointState{}},  // elastic compression and shear
      {0.1, 0.1 * kT, JointState{}},               // elastic tension
      {0.3, 0.1 * kT, JointState{}},               // breaks in tension
      {-0.5, 1.0 * kT - 0.4 * kT2, JointState{}},  // breaks in shear
      {-0.5, 0.7 * kT, broken_state()},            // sliding on a broken joint
      {0.05, 0.7 * kT, broken_state()},            // open
      {-0.4, 1.0 * kT, urd_hist},                  // with URD history
      {-0.4, 0.5 * kT + 0.5 * kT2, urd_hist},
  };
}

JointState mirrored(JointState s) {
  s.us_elastic = -s.us_elastic;
  s.us_total_prev = -s.us_total_prev;
  return s;
}

template <class Law>
void expect_antisymmetric(const Law& law) {
  for (const auto& c : regime_cases()) {
    const JointKinematics k = kin(c.s, c.us);
    const JointKinematics swapped{-k.du, -k.n, k.area};  // i <-> j
    const auto a = law.respond(k, c.state);
    const auto b = law.respond(swapped, mirrored(c.state));
    // Negation is exact in IEEE arithmetic and every product keeps its magnitude, so the swapped
    // evaluation is the exact negative: tolerance zero.
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(b.force[d], -a.force[d]);
      EXPECT_EQ(b.state.us_elastic[d], -a.state.us_elastic[d]);
      EXPECT_EQ(b.state.us_total_prev[d], -a.state.us_total_prev[d]);
    }
    EXPECT_EQ(b.state.flags, a.state.flags);
    EXPECT_EQ(b.state.dilation, a.state.dilation);
    EXPECT_EQ(b.event, a.event);
    EXPECT_EQ(law.energy(swapped, mirrored(c.state)), law.energy(k, c.state));
  }
}

TEST(JointLaws, ResponseIsAntisymmetricUnderSwappingParticles) {
  JointProperties p = base_props();
  p.dilation_deg = 10.0;
  p.dilation_limit = 1.5;
  expect_antisymmetric(MohrCoulombJoint(p));
  expect_antisymmetric(URDJoint(p));
}

template <class Law>
Vec3 energy_gradient(const Law& law, const JointKinematics& k, const JointState& st, double h) {
  Vec3 g = Vec3::Zero();
  for (int c = 0; c < 3; ++c) {
    JointKinematics kp = k, km = k;
    kp.du[c] += h;
    km.du[c] -= h;
    g[c] = (law.energy(kp, st) - law.energy(km, st)) / (2 * h);
  }
  return g;
}

TEST(JointLaws, ForceIsGradientOfEnergyInElasticRegime) {
  JointProperties p = base_props();
  p.dilation_deg = 15.0;
  const MohrCoulombJoint mc(p);
  const URDJoint urd(p);
  const Vec3 n = Vec3(-0.3, 0.5, 0.8).normalized();
  const Vec3 t = n.unitOrthogonal();
  const Vec3 t2 = n.cross(t);
  JointState hist = broken_state();  // URD history: sticking on a broken, dilated joint
  hist.us_elastic = 0.1 * t - 0.05 * t2;
  hist.us_total_prev = 0.4 * t + 0.1 * t2;
  hist.dilation = 0.02;
  struct Row {
    Vec3 du;
    JointState st;
  };
  // Every row is well inside the elastic regime (margins >> h), so the energy is a quadratic.
  const Row rows[] = {
      {-0.3 * n + 0.2 * t + 0.1 * t2, JointState{}},
      {0.1 * n - 0.15 * t, JointState{}},  // tension below the cut-off
      {Vec3(0.013, -0.021, 0.007), JointState{}},
      {-0.4 * n + 0.35 * t + 0.12 * t2, hist},  // MC: 2 * 0.37 < 1.6 tan 30 = 0.92
  };
  // Central differences of a quadratic are exact up to rounding: ~eps E / h = 1e-10 for E ~ 1.
  const double h = 1e-6;
  for (const auto& r : rows) {
    const JointKinematics k{r.du, n, kArea};
    const auto fm = mc.respond(k, r.st);
    const auto fu = urd.respond(k, r.st);
    EXPECT_FALSE(fm.state.sliding() || fm.state.open());
    EXPECT_FALSE(fu.state.sliding() || fu.state.open());
    EXPECT_EQ(fm.event, kJointNoEvent);
    EXPECT_EQ(fu.event, kJointNoEvent);
    EXPECT_NEAR((energy_gradient(mc, k, r.st, h) - fm.force).norm(), 0.0, 1e-8);
    EXPECT_NEAR((energy_gradient(urd, k, r.st, h) - fu.force).norm(), 0.0, 1e-8);
  }
}

}  // namespace
}  // namespace dlsm
