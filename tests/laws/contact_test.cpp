// The contact law (laws/contact.hpp) as a unit table: compression only, force = -dE/d(overlap), the Coulomb
// cap, the shear history turned with the contact plane.
#include "dlsm/laws/contact.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dlsm {
namespace {

const ContactProperties kProps{2.0e8, 1.0e8, std::tan(30.0 * M_PI / 180.0)};

TEST(ContactLaw, ApartOrJustTouchingGivesNoForceAndForgetsTheHistory) {
  ContactState s;
  s.shear = Vec3(1, 2, 0);
  s.flags = kContactTouching;
  for (double overlap : {-1e-3, 0.0}) {
    const auto r = LinearCoulombContact::respond(kProps, {Vec3::UnitZ(), overlap, Vec3(1e-3, 0, 0)}, s);
    EXPECT_EQ(r.force, Vec3::Zero());
    EXPECT_EQ(r.state.shear, Vec3::Zero());
    EXPECT_EQ(r.state.flags, 0);
  }
}

TEST(ContactLaw, NormalForcePushesApartAndIsMinusTheEnergyGradient) {
  const Vec3 n = Vec3(1, 2, -2).normalized();
  const double overlap = 3e-4;
  const auto r = LinearCoulombContact::respond(kProps, {n, overlap, Vec3::Zero()}, ContactState{});
  // On i, away from j (j is along +n): -kn overlap n.
  EXPECT_NEAR((r.force + kProps.kn * overlap * n).norm(), 0.0, 1e-9 * kProps.kn * overlap);
  EXPECT_TRUE(r.state.touching());
  EXPECT_FALSE(r.state.sliding());
  // |F^n| = dE/d(overlap): a central difference of the quadratic energy is exact to rounding.
  const double h = 1e-7;
  const double dE = (LinearCoulombContact::energy(kProps, overlap + h, ContactState{}) -
                     LinearCoulombContact::energy(kProps, overlap - h, ContactState{})) /
                    (2 * h);
  EXPECT_NEAR(dE, r.force.norm(), 1e-6 * r.force.norm());
}

TEST(ContactLaw, ShearIsIncrementalAndCappedByCoulomb) {
  const Vec3 n = Vec3::UnitZ();
  const double overlap = 1e-4, fn = kProps.kn * overlap;
  ContactState s;
  // Elastic: two small slips add up, the normal part of a slip is ignored.
  const Vec3 slip(1e-6, 0, 5e-6);
  auto r = LinearCoulombContact::respond(kProps, {n, overlap, slip}, s);
  r = LinearCoulombContact::respond(kProps, {n, overlap, slip}, r.state);
  EXPECT_NEAR(r.state.shear.x(), 2 * kProps.ks * 1e-6, 1e-12 * fn);
  EXPECT_EQ(r.state.shear.z(), 0.0);
  EXPECT_FALSE(r.state.sliding());
  // A large slip reaches the limit tan(phi) F^n, in the slip's direction, and says it slides.
  r = LinearCoulombContact::respond(kProps, {n, overlap, Vec3(0, 1e-3, 0)}, r.state);
  EXPECT_NEAR(r.state.shear.norm(), kProps.tan_friction * fn, 1e-12 * fn);
  EXPECT_GT(r.state.shear.y(), 0.99 * r.state.shear.norm());
  EXPECT_TRUE(r.state.sliding());
  // Energy: 1/2 kn overlap^2 + 1/2 |F^s|^2 / ks.
  EXPECT_NEAR(LinearCoulombContact::energy(kProps, overlap, r.state),
              0.5 * fn * overlap + 0.5 * r.state.shear.squaredNorm() / kProps.ks, 1e-15);
}

TEST(ContactLaw, ShearHistoryTurnsWithTheContactPlaneAndKeepsItsMagnitude) {
  ContactState s;
  s.shear = Vec3(3.0, 0, 0);
  s.flags = kContactTouching;
  // The contact normal turned by 30 degrees about y: the old shear force now has a normal part.
  const double a = M_PI / 6;
  const Vec3 n(std::sin(a), 0, std::cos(a));
  const auto r = LinearCoulombContact::respond(kProps, {n, 1e-3, Vec3::Zero()}, s);
  EXPECT_NEAR(r.state.shear.dot(n), 0.0, 1e-15);
  EXPECT_NEAR(r.state.shear.norm(), 3.0, 1e-14);
}

}  // namespace
}  // namespace dlsm
