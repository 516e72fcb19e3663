// Oda's crack tensors from the joint bonds (model/crack_tensor.hpp) against their definition for a
// persistent plane set, whose bonds all carry the planes' normal.
#include "dlsm/model/crack_tensor.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dlsm/joints/geometry.hpp"
#include "support/test_support.hpp"

namespace dlsm {
namespace {

Model plane_set_block(const JointParams& params) {
  LatticeSpec lat;
  const Body block = testing::box_body(Vec3(20, 12, 14));
  Joint jt;
  jt.name = "set";
  jt.params = params;
  jt.surfaces = joints::joint_set("set", 60.0, 30.0, Vec3(10, 6, 7), 4.0, block.shape.lo, block.shape.hi);
  return build_model(lat, {testing::rock_material()}, {block}, {jt});
}

TEST(CrackTensor, PlaneSetGivesItsAreaDensityTimesNormalNormalAndTheEquivalentContinuumsCompliance) {
  const double kn = 4e9, ks = 1e9;
  const Model m = plane_set_block(MohrCoulombJoint::Params{kn, ks, 0, 0, 30});
  const auto& g = m.joint_group<MohrCoulombJoint>();
  ASSERT_GT(g.size(), 100u);
  double area = 0, volume = 0;
  for (double a : g.area) area += a;
  for (double v : m.particles.volume) volume += v;
  EXPECT_NEAR(volume, 20.0 * 12 * 14, 1e-9);
  // The planes' unit normal (dip 60, dip direction 30: every bond's n^D is it or its opposite).
  const Vec3 n = g.normal[0];
  for (std::size_t e = 0; e < g.size(); ++e) ASSERT_NEAR(std::abs(g.normal[e].dot(n)), 1.0, 1e-12);
  const auto t = crack_tensors(m);
  ASSERT_EQ(t.size(), 1u);
  const double p32 = area / volume;  // sums in another order than the library's: rounding only
  const double tol = 1e-12 * p32;
  EXPECT_NEAR(t[0].second.xx + t[0].second.yy + t[0].second.zz, p32, tol);
  EXPECT_NEAR(t[0].second.xx, p32 * n.x() * n.x(), tol);
  EXPECT_NEAR(t[0].second.yz, p32 * n.y() * n.z(), tol);
  EXPECT_NEAR(t[0].second.xy, p32 * n.x() * n.y(), tol);
  ASSERT_TRUE(t[0].added_compliance.has_value());
  for (int a = 0; a < 3; ++a) {
    // Along axis a at angle beta to the normal (cos beta = n_a): cos^4 / kn + cos^2 sin^2 / ks per unit
    // spacing, the equivalent continuum's joint term with 1/s replaced by the area per volume.
    const double c2 = n[a] * n[a];
    const double expected = p32 * (c2 * c2 / kn + c2 * (1 - c2) / ks);
    EXPECT_NEAR((*t[0].added_compliance)[a], expected, 1e-12 * expected) << "axis " << a;
  }
}

TEST(CrackTensor, BartonBandisJointUsesItsInitialNormalStiffness) {
  BartonBandisJoint::Params bb;
  bb.jrc = 5;
  bb.jcs = 1e8;
  bb.residual_friction_deg = 30;
  bb.kni = 2e9;
  bb.vm = 1e-3;
  bb.ks = 5e8;
  const Model m = plane_set_block(bb);
  const MohrCoulombJoint::Params mc{2e9, 5e8, 0, 0, 30};
  const Model same = plane_set_block(mc);
  const auto a = crack_tensors(m), b = crack_tensors(same);
  ASSERT_TRUE(a[0].added_compliance && b[0].added_compliance);
  EXPECT_EQ(*a[0].added_compliance, *b[0].added_compliance);  // the same bonds, the same stiffnesses
}

}  // namespace
}  // namespace dlsm
