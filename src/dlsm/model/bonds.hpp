// Continuum bonds as a flat list (i, j) with parallel per-bond arrays. The reference direction and
// length come from a small table of distinct lattice vectors (a lattice has few), so a bond costs
// 12 bytes. Bonds are stored grouped by colour: no two bonds of one colour share a particle, so a
// colour can be scattered in parallel without atomics, and the summation order per particle is the
// colour order whatever the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "dlsm/core/types.hpp"

namespace dlsm {

enum BondState : std::uint8_t { kIntact = 0, kBrokenTension = 1, kBrokenShear = 2 };

struct BondGeometry {
  Vec3 n;    // unit vector from i to j in the reference configuration
  double l;  // reference length
};

struct ContinuumBonds {
  std::vector<Index> i, j;
  std::vector<std::uint16_t> dir;   // index into directions
  std::vector<std::uint8_t> law;    // index into the law table (material pair)
  std::vector<std::uint8_t> state;  // BondState
  std::vector<BondGeometry> directions;
  std::vector<std::size_t> color_begin;  // colour c spans [color_begin[c], color_begin[c+1])

  std::size_t size() const { return i.size(); }
  std::size_t colors() const { return color_begin.empty() ? 0 : color_begin.size() - 1; }
};

}  // namespace dlsm
