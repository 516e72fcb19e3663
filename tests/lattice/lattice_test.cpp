// Lattice generation, bond topology and slab partition.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

#include "dlsm/core/error.hpp"
#include "dlsm/joints/geometry.hpp"
#include "dlsm/kernels/kernels.hpp"
#include "dlsm/kernels/measures.hpp"
#include "dlsm/laws/stiffness.hpp"
#include "support/test_support.hpp"

namespace dlsm {
namespace {

TEST(Lattice, Cubic2BondsFaceAndEdgeNeighbours) {
  const Model m = testing::make_block({5, 4, 3}, 1.0, 1e9, 0.2);
  EXPECT_EQ(m.particles.size(), 5 * 4 * 3);
  // Bonds counted once: face bonds 3 n^3 - (n_y n_z + ...) and edge bonds in each plane 2 (a-1)(b-1) c.
  const long nx = 5, ny = 4, nz = 3;
  const long face = (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1);
  const long edge = 2 * ((nx - 1) * (ny - 1) * nz + (nx - 1) * ny * (nz - 1) + nx * (ny - 1) * (nz - 1));
  EXPECT_EQ(static_cast<long>(m.bonds.size()), face + edge);
  const auto counts = testing::bond_counts(m);
  for (Index i = 0; i < m.particles.size(); ++i) {
    const Vec3& x = m.particles.x0[static_cast<std::size_t>(i)];
    const bool interior = x.x() > 1 && x.x() < 4 && x.y() > 1 && x.y() < 3 && x.z() > 1 && x.z() < 2;
    if (interior) {
      EXPECT_EQ(counts[static_cast<std::size_t>(i)], 18);
    }
  }
  // Particles sit at cell centres (i + 1/2) d, so a box of n d holds n particles per side.
  EXPECT_DOUBLE_EQ(m.lo.x(), 0.5);
  EXPECT_DOUBLE_EQ(m.hi.z(), 2.5);
  // Only the 9 lattice vectors (counted once) appear in the direction table.
  EXPECT_EQ(m.bonds.directions.size(), 9u);
}

TEST(Lattice, AlphaMatchesSumOfSquaredLengthsOverVolumeInTheBulk) {
  for (auto type : {LatticeType::kCubic2, LatticeType::kBcc}) {
    LatticeSpec s;
    s.type = type;
    s.d = 0.2;
    const auto lc = lattice_constants(s);
    // Measure sum w l^2 / V (w: the bond's spring weight) on a block, counting only bonds of particles far
    // from the surface.
    const Model m = testing::make_block({3, 3, 3}, s.d, 1e9, 0.2, 2450, type);
    double sum = 0;
    long n = 0;
    std::vector<double> per(m.particles.x0.size(), 0.0);
    for (std::size_t e = 0; e < m.bonds.size(); ++e) {
      const double l = m.bonds.directions[m.bonds.dir[e]].l;
      const double wl2 = spring_weight(s, l) * l * l;
      per[static_cast<std::size_t>(m.bonds.i[e])] += 0.5 * wl2;
      per[static_cast<std::size_t>(m.bonds.j[e])] += 0.5 * wl2;
    }
    for (std::size_t i = 0; i < per.size(); ++i) {
      if (((m.particles.x0[i].array() - 1.5).abs() < 0.8).all()) {
        sum += per[i];
        ++n;
      }
    }
    EXPECT_NEAR(sum / (double(n) * lc.volume), lc.alpha, 1e-9 * lc.alpha) << to_string(type);
  }
  LatticeSpec c;
  c.d = 0.5;
  EXPECT_DOUBLE_EQ(lattice_constants(c).alpha, 15.0 / 0.5);  // design-notes: alpha = 15/d for cubic II
  c.type = LatticeType::kBcc;
  EXPECT_NEAR(lattice_constants(c).alpha, 10.0 / (2.0 * c.d / std::sqrt(3.0)),
              1e-12 * lattice_constants(c).alpha);
}

// Cauchy-Born on the lattice as built: a uniform strain (every component non-zero) applied to a block, the
// local strain and the bond forces of the code, and the virial stress of every interior particle (all its
// bonds present) against the isotropic Hooke's law sigma = lambda tr(eps) I + 2 mu eps of the input E, nu.
// The stress is exact up to rounding (sums of 14-18 bond terms): 1e-9 of the largest stress component.
TEST(Lattice, UniformStrainGivesTheIsotropicStress) {
  const double E = 1e9;
  const Sym3 eps{1e-4, -2e-4, 3e-4, 0.5e-4, -1.5e-4, 0.7e-4};
  for (auto type : {LatticeType::kCubic2, LatticeType::kBcc}) {
    for (double nu : {0.0, 0.1, 0.2, 0.25, 0.3, 0.4}) {
      Model m = testing::make_block({3, 3, 3}, 0.25, E, nu, 2450, type);
      auto& p = m.particles;
      for (std::size_t i = 0; i < p.x0.size(); ++i) p.u[i] = eps * p.x0[i];
      compute_strain(p, m.bonds);
      const auto stress =
          virial_to_stress(p, continuum_virial(p, m.bonds, m.continuum_laws<ElastoBrittle>()));
      const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
      const Mat3 expected = lambda * eps.trace() * Mat3::Identity() + 2 * mu * eps.matrix();
      const int full = type == LatticeType::kCubic2 ? 18 : 14;
      const auto counts = testing::bond_counts(m);
      int interior = 0;
      double worst = 0;
      for (std::size_t i = 0; i < p.x0.size(); ++i) {
        if (counts[i] != full) continue;
        ++interior;
        worst = std::max(worst, (stress[i].matrix() - expected).cwiseAbs().maxCoeff());
      }
      EXPECT_GT(interior, 100) << to_string(type);
      EXPECT_LT(worst, 1e-9 * expected.cwiseAbs().maxCoeff()) << to_string(type) << " nu = " << nu;
    }
  }
}

TEST(Lattice, BccBondsNearestAndSecondNeighbours) {
  const Model m = testing::make_block({3, 3, 3}, 0.25, 1e9, 0.2, 2450, LatticeType::kBcc);
  const auto counts = testing::bond_counts(m);
  int max_count = 0;
  for (int c : counts) max_count = std::max(max_count, c);
  EXPECT_EQ(max_count, 14);  // 8 nearest + 6 second neighbours
}

// The race-free scatter needs: every bond in exactly one slab, and no particle touched by the bonds of two
// different slabs of one parity.
template <class Bonds>
void expect_valid_slabs(const Bonds& b, std::size_t n_particles) {
  const auto& sl = b.slabs;
  ASSERT_EQ(sl.begin.front(), 0u);
  ASSERT_EQ(sl.begin.back(), b.size());
  EXPECT_GE(sl.count() * sl.width, n_particles);
  std::vector<std::array<long, 2>> owner(n_particles, {-1, -1});
  for (std::size_t s = 0; s < sl.count(); ++s) {
    ASSERT_LE(sl.begin[s], sl.begin[s + 1]);
    for (std::size_t e = sl.begin[s]; e < sl.begin[s + 1]; ++e) {
      const auto lo = static_cast<std::size_t>(std::min(b.i[e], b.j[e]));
      const auto hi = static_cast<std::size_t>(std::max(b.i[e], b.j[e]));
      EXPECT_EQ(lo / sl.width, s);
      EXPECT_LT(hi / sl.width, s + 2);
      for (std::size_t k : {lo, hi}) {
        long& o = owner[k][s % 2];
        EXPECT_TRUE(o < 0 || o == static_cast<long>(s))
            << "particle " << k << " in slabs " << o << " and " << s;
        o = static_cast<long>(s);
      }
    }
  }
}

TEST(Lattice, SlabsSeparateBondsOfOneParity) {
  // 20 x 12 x 14 = 3360 particles: the widest bond (edge bond (0, 1, 1)) spans 20 * 12 + 20 = 260 indices,
  // rounded up to a multiple of the 8 block lanes: 264. 3360 / 264 = 12.7 slabs fit; 12 (a multiple of 4)
  // of equal width: 3360 / 12 = 280.
  const Model m = testing::make_block({20, 12, 14}, 1.0, 1e9, 0.2);
  ASSERT_EQ(m.particles.size(), 20 * 12 * 14);
  EXPECT_EQ(m.bonds.slabs.width, 280u);
  EXPECT_EQ(m.bonds.slabs.count(), 12u);
  expect_valid_slabs(m.bonds, static_cast<std::size_t>(m.particles.size()));

  // With a joint set: the kept continuum bonds and the joint bonds are partitioned separately.
  const Model mj = testing::make_jointed_block();
  ASSERT_GT(mj.joint_group<MohrCoulombJoint>().size(), 0u);
  expect_valid_slabs(mj.bonds, static_cast<std::size_t>(mj.particles.size()));
  expect_valid_slabs(mj.joint_group<MohrCoulombJoint>(), static_cast<std::size_t>(mj.particles.size()));
}

TEST(Stiffness, DesignNotesConventionGivesIsotropicCubicConstants) {
  // For cubic II (alpha = 15/d): C11 = (3kn + 2ks)/d must equal the P-wave modulus and
  // C44 = (2kn + 3ks)/(2d) the shear modulus.
  const double E = 32e9, d = 0.1;
  for (double nu : {0.0, 0.1, 0.2, 0.25}) {
    const auto k = spring_stiffness(E, nu, 15.0 / d);
    const double M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
    const double G = E / (2 * (1 + nu));
    EXPECT_NEAR((3 * k.kn + 2 * k.ks) / d, M, 1e-9 * M);
    EXPECT_NEAR((2 * k.kn + 3 * k.ks) / (2 * d), G, 1e-9 * G);
  }
}

TEST(ModelBuild, BodyWithoutParticlesIsAnInputError) {
  LatticeSpec lat;
  lat.d = 1.0;
  Material m{"rock", 1e9, 0.2, 2450};
  Body a{"block", {Vec3::Zero(), Vec3(4, 4, 4), {}}, 0, 0, Vec3::Zero(), Vec3::Zero()};
  Body tiny{"sliver", {Vec3(0.1, 0.1, 0.1), Vec3(0.2, 0.2, 0.2), {}}, 0, 0, Vec3::Zero(), Vec3::Zero()};
  try {
    build_model(lat, {m}, {a, tiny});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("body 'sliver' contains no particles"), std::string::npos)
        << e.what();
  }
}

TEST(ModelBuild, HalfSpacesCutTheBox) {
  LatticeSpec lat;
  lat.d = 1.0;
  Material m{"rock", 1e9, 0.2, 2450};
  // Keep z <= x: a wedge holding about half of a 10^3 box.
  Body b{"wedge",
         {Vec3::Zero(), Vec3(10, 10, 10), {{Vec3::Zero(), Vec3(-1, 0, 1).normalized()}}},
         0,
         0,
         Vec3::Zero(),
         Vec3::Zero()};
  const Model model = build_model(lat, {m}, {b});
  for (const auto& x : model.particles.x0) EXPECT_LE(x.z(), x.x() + 1e-9);
  EXPECT_EQ(model.particles.size(), 10 * 55);  // per y layer: sum_{i=1..10} i particles with z <= x
}

}  // namespace
}  // namespace dlsm
