// Joint bonds that take the rock's local rotation out of their relative displacement
// (solver.joint_rotation = "removed", model/joint_rotation.hpp): rigid rotations load nothing, the forces
// are the gradient of the stored energy, and they exert no net force or torque.
#include <gtest/gtest.h>

#include <random>

#include "dlsm/joints/joints.hpp"
#include "dlsm/kernels/kernels.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm {
namespace {

// A 5 m cube (d = 1 m) cut by an inclined elastic joint (dip 60, dip direction 90), with a solver that
// removes the rotation.
struct JointedCube {
  Model m;
  Solver s;
  JointedCube()
      : m([] {
          LatticeSpec lat;
          lat.d = 1.0;
          Material mat{"rock", 1e9, 0.2, 2450};
          Body b{"cube", {Vec3::Zero(), Vec3(5, 5, 5), {}}, 0, 0, Vec3::Zero(), Vec3::Zero()};
          Joint j;
          j.name = "inclined";
          auto& jp = std::get<MohrCoulombJoint::Params>(j.params);
          jp.kn = 4e9;
          jp.ks = 2e9;
          jp.friction_deg = 30;
          jp.cohesion = 1e12;  // elastic: the energy is a quadratic form
          jp.tensile_strength = 1e12;
          j.surfaces.push_back(
              {"inclined", joints::plane_in_box(60, 90, Vec3(2.4, 2.5, 2.6), Vec3::Zero(), Vec3(5, 5, 5))});
          return build_model(lat, {mat}, {b}, {j});
        }()),
        s(m, 1e-5, Kinematics::kSmall, JointRotation::kRemoved) {}

  // Forces of all bonds at the current u (continuum, joint and the joints' reactions on the clusters).
  std::vector<Vec3> forces() {
    auto& p = m.particles;
    compute_strain(p, m.bonds);
    std::vector<std::size_t> broken;
    compute_bond_forces(p, m.bonds, m.continuum_laws<ElastoBrittle>(), broken, nullptr);
    compute_joint_rotations(p, m.bonds, m.rotation_stencil, 0, p.size());
    clear_joint_couples(p, m.rotation_stencil);
    std::vector<JointEvent> events;
    add_joint_forces(p, m.joint_group<MohrCoulombJoint>(), events, nullptr);
    add_rotation_reactions(p, m.bonds, m.rotation_stencil, 0, p.size(), nullptr);
    return p.f;
  }
  // The joint part of forces(): all forces minus the continuum bonds'.
  std::vector<Vec3> joint_forces_now() {
    const auto all = forces();
    auto& p = m.particles;
    compute_strain(p, m.bonds);
    std::vector<std::size_t> broken;
    compute_bond_forces(p, m.bonds, m.continuum_laws<ElastoBrittle>(), broken, nullptr);
    std::vector<Vec3> f(all.size());
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = all[i] - p.f[i];
    return f;
  }
  double joint_energy_now() {
    auto& p = m.particles;
    compute_joint_rotations(p, m.bonds, m.rotation_stencil, 0, p.size());
    return joint_energy(p, m.joint_group<MohrCoulombJoint>());
  }
};

TEST(JointRotation, StencilHoldsTheParticlesOfEveryJointBond) {
  JointedCube c;
  const auto& g = c.m.joint_group<MohrCoulombJoint>();
  ASSERT_GT(g.size(), 0u);
  ASSERT_FALSE(c.m.rotation_stencil.empty());
  EXPECT_EQ(c.m.particles.joint_rotation.size(), c.m.particles.x0.size());
  const auto& st = c.m.rotation_stencil.particle;
  for (std::size_t e = 0; e < g.size(); ++e) {
    EXPECT_TRUE(std::binary_search(st.begin(), st.end(), g.i[e]));
    EXPECT_TRUE(std::binary_search(st.begin(), st.end(), g.j[e]));
  }
}

TEST(JointRotation, ARigidRotationLoadsNoJointBond) {
  JointedCube c;
  auto& p = c.m.particles;
  const Vec3 w(2e-4, -3e-4, 1e-4);  // small: the linearised rotation u = w x x is exact for the springs
  for (std::size_t i = 0; i < p.x0.size(); ++i) p.u[i] = w.cross(p.x0[i]) + Vec3(1e-3, 2e-3, -1e-3);
  const auto f = c.forces();
  double scale = 0;
  for (std::size_t i = 0; i < p.x0.size(); ++i) scale = std::max(scale, w.norm() * 1e9 * 1.0);  // E w d^2
  for (std::size_t i = 0; i < p.x0.size(); ++i) EXPECT_LT(f[i].norm(), 1e-9 * scale) << i;
  EXPECT_LT(c.joint_energy_now(), 1e-18 * 1e9 * w.squaredNorm());
  // With the rotation kept (the paper's Eq. 29) the same motion loads the joint bonds.
  p.joint_rotation = {};
  EXPECT_GT(joint_energy(p, c.m.joint_group<MohrCoulombJoint>()), 1e-3 * 2e9 * w.squaredNorm());
}

TEST(JointRotation, JointForcesAreMinusTheGradientOfTheJointEnergy) {
  JointedCube c;
  auto& p = c.m.particles;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1e-4, 1e-4);
  for (auto& u : p.u) u = Vec3(U(rng), U(rng), U(rng));
  const auto f = c.joint_forces_now();
  const std::vector<Vec3> u0 = p.u;
  double fmax = 0;
  for (const auto& v : f) fmax = std::max(fmax, v.norm());
  ASSERT_GT(fmax, 0.0);
  // Directional derivatives along random directions, by central differences: the energy is quadratic
  // (elastic joint, no contact change), so the difference is exact up to rounding: 1e-6 relative.
  for (int trial = 0; trial < 4; ++trial) {
    std::vector<Vec3> dir(u0.size());
    for (auto& d : dir) d = Vec3(U(rng), U(rng), U(rng)) * 1e2;  // |d| ~ 0.01 per particle
    const double h = 1e-4;
    for (std::size_t i = 0; i < u0.size(); ++i) p.u[i] = u0[i] + h * dir[i];
    const double ep = c.joint_energy_now();
    for (std::size_t i = 0; i < u0.size(); ++i) p.u[i] = u0[i] - h * dir[i];
    const double em = c.joint_energy_now();
    p.u = u0;
    double work = 0, scale = 0;
    for (std::size_t i = 0; i < u0.size(); ++i) {
      work += f[i].dot(dir[i]);
      scale += f[i].norm() * dir[i].norm();
    }
    EXPECT_NEAR(-(ep - em) / (2 * h), work, 1e-6 * scale) << "trial " << trial;
  }
}

TEST(JointRotation, JointForcesExertNoNetForceOrTorque) {
  JointedCube c;
  auto& p = c.m.particles;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1e-4, 1e-4);
  for (auto& u : p.u) u = Vec3(U(rng), U(rng), U(rng));
  const auto fjoint = c.joint_forces_now();
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  double scale = 0;
  for (std::size_t i = 0; i < fjoint.size(); ++i) {
    const Vec3& fj = fjoint[i];
    force += fj;
    torque += p.x0[i].cross(fj);
    scale += fj.norm() * 5.0;
  }
  // Pair forces (Newton's third law) sum to zero; the energy does not change under an infinitesimal
  // rotation, so its gradient has no moment about any point.
  EXPECT_LT(force.norm(), 1e-12 * scale);
  EXPECT_LT(torque.norm(), 1e-12 * scale);
  EXPECT_GT(scale, 0.0);
}

}  // namespace
}  // namespace dlsm
