// In-situ stress: after initialisation with fixed boundaries the interior carries the input stress and
// the model is in equilibrium.
#include "dlsm/model/insitu.hpp"

#include <gtest/gtest.h>

#include "dlsm/io/case.hpp"
#include "dlsm/joints/joints.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm {
namespace {

Model block_with_joint(double size, bool with_joint) {
  LatticeSpec lat;
  lat.d = 1.0;
  Material m{"rock", 10e9, 0.2, 2600};
  Body b{"block", {Vec3::Zero(), Vec3::Constant(size), {}}, 0, 0, Vec3::Zero(), Vec3::Zero()};
  std::vector<Joint> joints;
  if (with_joint) {
    Joint j;
    j.name = "j";
    std::get<MohrCoulombJoint::Params>(j.params).kn = 5e9;
    std::get<MohrCoulombJoint::Params>(j.params).ks = 2e9;
    std::get<MohrCoulombJoint::Params>(j.params).friction_deg = 40;
    std::get<MohrCoulombJoint::Params>(j.params).cohesion =
        5e6;  // strong enough to hold the in-situ shear traction
    j.surfaces.push_back(
        {"j", joints::plane_in_box(30, 45, Vec3::Constant(size / 2), Vec3::Zero(), Vec3::Constant(size))});
    joints.push_back(j);
  }
  return build_model(lat, {m}, {b}, joints);
}

// All six faces fixed (every component): rollers could not hold the in-situ shear tractions, and the
// lattice's softer surface layer would sag under a stress gradient.
Conditions fixed_box(const Model& m) {
  Conditions c;
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {-1, 1}) {
      io::Selection s;
      s.kind = io::Selection::Kind::kFace;
      s.axis = axis;
      s.side = side;
      c.constraints.push_back({io::select(m, s), std::uint8_t{kFixX | kFixY | kFixZ}, Vec3::Zero(), {}});
    }
  c.damping.local = 0.8;
  return c;
}

TEST(InSitu, InteriorCarriesTheInputStressInEquilibrium) {
  const InitialStress s{{-2e6, -1e6, -3e6, 0.2e6, -0.1e6, 0.15e6}, {}, 0};
  const double L = 14.0;
  for (bool joint : {false, true}) {
    Model m = block_with_joint(L, joint);
    apply_initial_stress(m, s);
    Solver solver(m, stable_time_step(m, 0.5));
    solver.set_conditions(fixed_box(m));
    solver.step(true);
    const double ratio0 = solver.metrics().unbalanced_ratio;
    for (int k = 0; k < 600; ++k) solver.step(k % 10 == 9);
    const double ratio = solver.metrics().unbalanced_ratio;
    const auto stress = solver.particle_stress();
    const Vec3 nj = normal_from_dip(30, 45);
    double worst = 0;
    int counted = 0;
    for (std::size_t i = 0; i < stress.size(); ++i) {
      const Vec3& x = m.particles.x0[i];
      // Interior: two particles from the faces and, with the joint, three from its plane. Every joint
      // bond of a triangle carries the same traction sigma n A^D, whereas the continuum bonds it replaced
      // carried unequal forces (face and edge bonds), so the particles next to the joint relax at the
      // start; the disturbance decays away from the joint (measured: 8 %, 1.6 %, 0.5 % of the largest
      // component at 1, 2, 3 particle sizes).
      if ((x.array() < 2.0).any() || (x.array() > L - 2.0).any()) continue;
      if (joint && std::abs((x - Vec3::Constant(L / 2)).dot(nj)) < 3.0) continue;
      ++counted;
      const Mat3 diff = stress[i].matrix() - s.stress.matrix();
      worst = std::max(worst, diff.cwiseAbs().maxCoeff());
    }
    std::printf(
        "joint %d: ratio at start %.2e, after 600 steps %.2e; %d interior particles, worst stress error %.3e "
        "Pa\n",
        joint, ratio0, ratio, counted, worst);
    ASSERT_GT(counted, 100);
    if (!joint) {
      // Intact: the pre-strained lattice is in equilibrium from the first step and carries the input stress
      // to the rounding of its sums (18 bond terms of up to 3e6 Pa, each good to 1e-16): measured 1.4e-9 Pa,
      // ratios 2e-17. Bounds: 1e-13 of the largest component (3e-7 Pa), ratios 1e-14.
      EXPECT_LT(worst, 1e-13 * 3e6);
      EXPECT_LT(ratio0, 1e-14);
      EXPECT_LT(ratio, 1e-14);
    } else {
      // With the joint, the particles next to it relax at the start (above); beyond three particle sizes the
      // disturbance is 0.8 % of the largest component (2.4e4 Pa measured): 1 %. After 600 steps of local
      // damping it has died out: ratio 5.7e-13 measured (from 1.1e-2 at the start), bound 1e-11.
      EXPECT_LT(worst, 0.01 * 3e6);
      EXPECT_LT(ratio, 1e-11);
    }
  }
}

TEST(InSitu, JointBondsCarryTheTraction) {
  Model m = block_with_joint(10.0, true);
  const InitialStress s{{-2e6, -1e6, -3e6, 0.2e6, -0.1e6, 0.15e6}, {}, 0};
  apply_initial_stress(m, s);
  ASSERT_GT(m.joint_group<MohrCoulombJoint>().size(), 0u);
  for (std::size_t e = 0; e < m.joint_group<MohrCoulombJoint>().size(); ++e) {
    const auto k = joint_kinematics(m.particles, m.joint_group<MohrCoulombJoint>(), e);
    const Vec3 f = m.joint_group<MohrCoulombJoint>()
                       .laws[0]
                       .respond(k, m.joint_group<MohrCoulombJoint>().state[e])
                       .force;
    const Vec3 expected =
        m.joint_group<MohrCoulombJoint>().area[e] * (s.stress * m.joint_group<MohrCoulombJoint>().normal[e]);
    EXPECT_LT((f - expected).norm(), 1e-9 * expected.norm()) << e;
  }
}

TEST(InSitu, StressVaryingWithDepthBalancesGravity) {
  // sigma_zz = rho g (z - top): the gradient balances the weight, so a gravity-loaded block with rollers
  // stays in equilibrium.
  Model m = block_with_joint(10.0, false);
  const double rho = 2600, g = 9.81, K0 = 0.5;
  InitialStress s;
  s.reference_z = 9.5;
  s.gradient = Sym3{K0 * rho * g, K0 * rho * g, rho * g, 0, 0, 0};
  apply_initial_stress(m, s);
  Solver solver(m, stable_time_step(m, 0.5));
  auto c = fixed_box(m);
  c.gravity = Vec3(0, 0, -g);
  solver.set_conditions(c);
  for (int k = 0; k < 400; ++k) solver.step(k % 10 == 9);
  const auto stress = solver.particle_stress();
  double worst = 0;
  for (std::size_t i = 0; i < stress.size(); ++i) {
    const Vec3& x = m.particles.x0[i];
    if ((x.array() < 2.0).any() || (x.array() > 8.0).any()) continue;
    worst = std::max(worst, std::abs(stress[i].zz - s.at(x.z()).zz) / (rho * g * 10));
  }
  std::printf("depth-varying: worst sigma_zz error %.3e of the stress at the bottom; ratio %.2e\n", worst,
              solver.metrics().unbalanced_ratio);
  // The gradient's pre-strain balances the weight exactly: the error is the rounding of the virial sums,
  // 2.3e-16 of the stress at the bottom measured; bound 1e-12.
  EXPECT_LT(worst, 1e-12);
}

}  // namespace
}  // namespace dlsm
