// The slab decomposition of a distributed step (solver/domain.hpp): what each rank owns and reads.
#include "dlsm/solver/domain.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

void expect_valid(const Model& m, const Domain& d) {
  const std::size_t n = m.particles.x0.size();
  const BondSlabs& sl = m.bonds.slabs;
  std::size_t next = 0, bonds = 0;
  for (const auto& s : d.shares) {
    // The owned ranges cover the particles once, in rank order, cut at even slabs.
    EXPECT_EQ(s.owned.first, next);
    next = s.owned.last;
    EXPECT_EQ(s.slab_first % 2, 0u);
    if (s.owned.size() == 0) continue;
    EXPECT_EQ(s.owned.first, s.slab_first * sl.width);
    bonds += sl.begin[s.slab_last] - sl.begin[s.slab_first];
    // Every continuum bond touching an owned particle is in the force window; every bond touching a particle
    // whose strain the force window's bonds read is in the strain window; all they read is in `read`.
    for (std::size_t e = 0; e < m.bonds.size(); ++e) {
      const auto i = static_cast<std::size_t>(m.bonds.i[e]), j = static_cast<std::size_t>(m.bonds.j[e]);
      const std::size_t slab = std::min(i, j) / sl.width;
      const bool in_force = slab >= s.window.force.lo && slab < s.window.force.hi;
      const bool in_strain = slab >= s.window.strain.lo && slab < s.window.strain.hi;
      if (s.owned.contains(i) || s.owned.contains(j)) {
        EXPECT_TRUE(in_force) << e;
      }
      if (in_force) {
        EXPECT_TRUE(in_strain) << e;
      }
      if (in_strain) {
        EXPECT_TRUE(s.read.contains(i) && s.read.contains(j)) << e;
      }
    }
    std::size_t g = 0;
    for_each_group(m.joint_groups, [&](const auto& grp) {
      const SlabRange w = s.joint[g++];
      for (std::size_t e = 0; e < grp.size(); ++e) {
        const auto i = static_cast<std::size_t>(grp.i[e]), j = static_cast<std::size_t>(grp.j[e]);
        const std::size_t slab = std::min(i, j) / grp.slabs.width;
        if (s.owned.contains(i) || s.owned.contains(j)) {
          EXPECT_TRUE(slab >= w.lo && slab < w.hi) << e;
          EXPECT_TRUE(s.read.contains(i) && s.read.contains(j)) << e;
        }
      }
    });
  }
  EXPECT_EQ(next, n);
  EXPECT_EQ(bonds, m.bonds.size());  // each bond owned once
  // A rank's ghosts are what the others own of its read range, nothing else.
  for (int to = 0; to < d.size; ++to) {
    std::size_t ghosts = 0;
    for (int from = 0; from < d.size; ++from) ghosts += ghosts_from(d, from, to).size();
    const auto& s = d.shares[static_cast<std::size_t>(to)];
    EXPECT_EQ(ghosts + s.owned.size(), s.owned.size() > 0 ? s.read.size() : 0u);
  }
}

TEST(Domain, SharesCoverTheParticlesOnceAndWindowsHoldEveryBondTheyNeed) {
  const Model m = make_block(Vec3(8, 8, 40), 0.5, 1e9, 0.2);  // 16 x 16 x 80 particles
  ASSERT_GE(m.bonds.slabs.count(), 16u);
  for (int size : {1, 2, 3, 4, 8}) {
    SCOPED_TRACE(size);
    for (int rank = 0; rank < size; ++rank) {
      const Domain d = decompose(m, rank, size);
      EXPECT_EQ(d.mine().owned.size() > 0, true);
      expect_valid(m, d);
    }
  }
}

TEST(Domain, JointBondsAreOwnedOnceAndBalancedWithTheContinuumBonds) {
  const Model m = make_jointed_block();
  ASSERT_GT(m.joint_bond_count(), 0u);
  for (int size : {2, 3}) {
    const Domain d = decompose(m, 0, size);
    expect_valid(m, d);
    std::size_t owned = 0;
    for (const auto& s : d.shares)
      for_each_group(m.joint_groups, [&](const auto& g) {
        const auto [lo, hi] = owned_bonds(g, s.owned);
        owned += hi - lo;
      });
    EXPECT_EQ(owned, m.joint_bond_count());
  }
}

TEST(Domain, MoreRanksThanSlabPairsLeaveSomeRanksWithout) {
  const Model m = make_block(Vec3(4, 4, 4), 0.5, 1e9, 0.2);  // 512 particles: 2 slabs, one pair
  const Domain d = decompose(m, 0, 3);
  std::size_t with = 0;
  for (const auto& s : d.shares) with += s.owned.size() > 0 ? 1 : 0;
  EXPECT_EQ(with, 1u);
  expect_valid(m, d);
}

}  // namespace
}  // namespace dlsm
