// One model stepped by several MPI ranks (issue 17): its particles cut into one run of continuum slabs per
// rank (pairs of slabs, balanced by bonds), each rank integrating its own particles and evaluating the bonds
// that touch them. The slabs are those the serial sweep already uses, so every particle receives its bond
// contributions in the serial order (even slab, then odd, each in stored order) and a distributed step is
// bitwise the serial one on any number of ranks. A bond between two ranks' particles is evaluated by both,
// from the same inputs, so its state (broken, sliding, history) is the same on both sides.
//
// Per step a rank reads the displacements of ghost particles (two slabs on each side: the strain of the
// particles its boundary bonds join needs their neighbours too) and the continuum bonds its neighbours broke
// there (their moment matrices change); both travel in one message to each neighbour after the integration.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "dlsm/model/model.hpp"

namespace dlsm {

struct ParticleRange {
  std::size_t first = 0;
  std::size_t last = 0;  // one past
  std::size_t size() const { return last > first ? last - first : 0; }
  bool contains(std::size_t i) const { return i >= first && i < last; }
};

// The rows of the state arrays that a rank owns and keeps current (what synchronize() gathers from it, and a
// checkpoint written by every rank writes): its particles, the continuum bonds of its slabs, and each joint
// group's bonds whose lower particle it owns (JointLaws order). Rows are [first, last).
struct OwnedRows {
  ParticleRange particles;
  std::pair<std::size_t, std::size_t> bonds;
  std::vector<std::pair<std::size_t, std::size_t>> joint;
};

// What one rank does in a distributed step.
struct RankShare {
  ParticleRange owned;         // the particles it integrates
  std::size_t slab_first = 0;  // its continuum slabs [slab_first, slab_last): even boundaries
  std::size_t slab_last = 0;
  SlabWindow window;             // the continuum strain and force passes' slabs
  std::vector<SlabRange> joint;  // each joint group's force pass (JointLaws order)
  ParticleRange read;            // every particle its passes read (owned and ghosts)
};

struct Domain {
  int rank = 0;
  int size = 1;
  std::vector<RankShare> shares;  // every rank's, so that each knows what the others need
  // Every rank's owned particles as the blocks of an all-gather (first index, count), in rank order.
  std::vector<std::size_t> owned_first, owned_count;
  std::vector<OwnedRows> rows;  // every rank's, in rank order (fixed by the decomposition)
  const RankShare& mine() const { return shares[static_cast<std::size_t>(rank)]; }
  bool distributed() const { return size > 1; }
};

// Cuts the model into `size` runs of slab pairs with about equal bond counts (continuum and joint bonds;
// a rank may get none when the model has fewer pairs than ranks). Throws InputError for what a distributed
// step does not support (large kinematics, contacts) and RuntimeError if the bond storage breaks an
// assumption of the decomposition.
Domain decompose(const Model& m, int rank, int size);

// The ghost particles rank `to` reads that rank `from` owns (empty if none).
ParticleRange ghosts_from(const Domain& d, int from, int to);

// The bonds of a group owned by rank r: those whose lower particle it owns (a contiguous run: bonds are
// stored in order of their lower particle).
template <class Bonds>
std::pair<std::size_t, std::size_t> owned_bonds(const Bonds& b, const ParticleRange& owned) {
  auto lower = [&](std::size_t e) { return static_cast<std::size_t>(std::min(b.i[e], b.j[e])); };
  std::size_t lo = 0, hi = b.size();
  // First bond whose lower particle is >= x.
  auto first_at = [&](std::size_t x) {
    std::size_t a = lo, c = hi;
    while (a < c) {
      const std::size_t mid = a + (c - a) / 2;
      if (lower(mid) < x)
        a = mid + 1;
      else
        c = mid;
    }
    return a;
  };
  const std::size_t first = first_at(owned.first);
  return {first, std::max(first, first_at(owned.last))};
}

}  // namespace dlsm
