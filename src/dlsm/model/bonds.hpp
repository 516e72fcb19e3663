// Continuum bonds as a flat list (i, j) with parallel per-bond arrays. The reference direction and
// length come from a small table of distinct lattice vectors (a lattice has few), so a bond costs
// 12 bytes. Bonds are stored grouped by slab (see BondSlabs): the bonds of all even slabs can be
// scattered in parallel without atomics, then those of all odd slabs, and the summation order per
// particle depends only on the model, whatever the thread count.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/laws/continuum.hpp"

namespace dlsm {

struct BondGeometry {
  Vec3 n;    // unit vector from i to j in the reference configuration
  double l;  // reference length
};

// Slab partition of a bond list over the particle index range. The particles are cut into slabs of
// `width` consecutive indices, width >= max |j - i| over the bonds, and a bond belongs to the slab of
// min(i, j); so a bond of slab s touches particles of slabs s and s + 1 only. Two bonds of different even
// slabs never share a particle, nor two of different odd slabs: a bond loop runs all even slabs in
// parallel (each slab's bonds in stored order, on one thread), a barrier, then all odd slabs. Each
// particle receives its even-slab contributions in stored order, then its odd-slab ones, whatever the
// number of threads: results are bitwise the same on any thread count. The width depends on the model
// only (never on the thread count). Slab s spans particles [s * width, (s + 1) * width) and the bonds
// [begin[s], begin[s + 1]); there are ceil(n_particles / width) slabs (at least one).
//
// Lane blocks (continuum bonds only, see arrange_lane_blocks in slabs.hpp): each slab stores first
// [begin[s], blocks_end[s]), a sequence of blocks, each of up to kBlockLanes bonds with one direction and
// one law, on the lanes l of a chunk of kBlockLanes particles i0 + l (i0 a multiple of kBlockLanes) with
// j = i0 + l + a constant offset. A block's particles are contiguous in memory, so the block kernel
// evaluates its bonds as SIMD lanes. blocks[k] describes block k (the kernel reads these 12 bytes
// instead of 8 bonds' i, j, dir and law); its bonds are stored in lane order, popcount(mask) of them;
// slab s has the blocks blocks[s] (one vector per slab: built in parallel, never copied into one). The
// blocks of one chunk are consecutive. A lane without a bond is computed on real particles (i0 + l,
// j0 + l < n, in the slab's two slabs) and its result discarded. The rest of the slab, [blocks_end[s],
// begin[s + 1]), is in (i, j) order and evaluated bond by bond. The width is a multiple of kBlockLanes so
// that a chunk never straddles two slabs. Empty blocks_end: no blocks.
inline constexpr std::size_t kBlockLanes = 8;

struct LaneBlockInfo {
  std::uint32_t i0;   // first particle of the chunk
  std::uint32_t off;  // j - i of every lane
  std::uint16_t dir;  // direction of every lane (index into ContinuumBonds::directions)
  std::uint8_t law;   // law of every lane
  std::uint8_t mask;  // bit l: lane l has a bond
};
static_assert(sizeof(LaneBlockInfo) == 12);

// The slabs [lo, hi) a pass visits: a distributed step's share (solver/domain.hpp); all of them by default.
struct SlabRange {
  std::size_t lo = 0;
  std::size_t hi = static_cast<std::size_t>(-1);
};
// The continuum bonds' windows of a step: the strain pass and the force pass.
struct SlabWindow {
  SlabRange strain;
  SlabRange force;
};

struct BondSlabs {
  std::size_t width = 1;
  std::vector<std::size_t> begin{0, 0};
  std::vector<std::size_t> blocks_end;
  std::vector<std::vector<LaneBlockInfo>> blocks;  // per slab
  std::size_t count() const { return begin.empty() ? 0 : begin.size() - 1; }
  // First bond of slab s that is not in a lane block.
  std::size_t tail_begin(std::size_t s) const { return blocks_end.empty() ? begin[s] : blocks_end[s]; }
  // The lane blocks of slab s (none when the blocks are cleared).
  std::span<const LaneBlockInfo> slab_blocks(std::size_t s) const {
    return blocks.empty() ? std::span<const LaneBlockInfo>{} : std::span<const LaneBlockInfo>{blocks[s]};
  }
  // Number of lane blocks of all slabs.
  std::size_t block_count() const {
    std::size_t k = 0;
    for (const auto& v : blocks) k += v.size();
    return k;
  }
  // Number of bonds in lane blocks.
  std::size_t in_blocks() const {
    std::size_t k = 0;
    for (std::size_t s = 0; s < count(); ++s) k += tail_begin(s) - begin[s];
    return k;
  }
  void clear_blocks() {
    blocks_end.clear();
    blocks.clear();
  }
};

struct ContinuumBonds {
  std::vector<Index> i, j;
  std::vector<std::uint16_t> dir;   // index into directions
  std::vector<std::uint8_t> law;    // index into the law table (material pair)
  std::vector<std::uint8_t> state;  // BondState
  // With contacts (model/contacts.hpp; empty without): 1 once a broken bond has handed its pair over to
  // contact detection (its particles moved release_distance apart, not in compression); it then has no force.
  std::vector<std::uint8_t> released;
  double release_distance = 0;  // m
  std::size_t releases = 0;     // bonds released so far (a new one makes the contacts rebuild their list)
  std::vector<BondGeometry> directions;
  BondSlabs slabs;

  std::size_t size() const { return i.size(); }
};

}  // namespace dlsm
