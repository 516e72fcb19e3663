// Regular lattices (cubic II, bcc II), body shapes, and bond generation.
#pragma once

#include <string>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/particles.hpp"

namespace dlsm {

enum class LatticeType { kCubic2, kBcc };

struct LatticeSpec {
  LatticeType type = LatticeType::kCubic2;
  double d = 1.0;              // particle size
  double gap_threshold = 0.5;  // bond when |xB - xA| - d < gap_threshold * d
};

// Lattice constants derived from the type and the particle size.
struct LatticeConstants {
  double alpha;        // sum l^2 / V over bonds counted once (Eq. 28), per unit volume of bulk lattice
  double volume;       // volume per particle
  double face_area;    // area per particle on a face layer normal to an axis
  double face_layer;   // thickness within which particles count as on a face
  double bond_radius;  // centre distance below which two particles bond
};
LatticeConstants lattice_constants(const LatticeSpec& spec);
std::string to_string(LatticeType t);

// A half-space (x - point) . normal <= 0; the normal points out of the body.
struct HalfSpace {
  Vec3 point;
  Vec3 normal;  // unit
};

// A body is a box intersected with any number of half-spaces.
struct BodyShape {
  Vec3 lo, hi;
  std::vector<HalfSpace> cuts;
  bool contains(const Vec3& x, double tol) const;
};

// Lattice points inside [lo, hi] of a lattice anchored at origin, in lattice (x fastest) order.
std::vector<Vec3> lattice_points(const LatticeSpec& spec, const Vec3& origin, const Vec3& lo, const Vec3& hi);

// Bonds between all particle pairs closer than bond_radius (kd-tree, O(N log N)); i < j,
// ordered by i then j. Returns the bonds with directions deduplicated into a table; not yet partitioned into
// slabs.
ContinuumBonds generate_bonds(const std::vector<Vec3>& x0, double bond_radius, double d);

// Slab partition of the pairs (i[e], j[e]) over n_particles (see BondSlabs): width = max(max |j - i|,
// kMinSlabWidth) rounded up to a multiple of kBlockLanes, widened (when 8 or more slabs fit) so that the
// slabs are of equal size and a multiple of 4 of them; slab of a pair = min(i, j) / width. Fills order with
// the stable permutation that stores the pairs slab by slab (order[k] = the pair stored at k), or leaves it
// empty when they already are in slab order (bonds generated in i order, and any subset of them, are).
inline constexpr std::size_t kMinSlabWidth = 256;
BondSlabs slab_partition(const std::vector<Index>& i, const std::vector<Index>& j, Index n_particles,
                         std::vector<std::uint32_t>& order);

// Reorders arr by order (arr'[k] = arr[order[k]]).
template <class T, class I>
void apply_order(std::vector<T>& arr, const std::vector<I>& order) {
  if (order.empty()) return;
  std::vector<T> copy(arr.size());
  for (std::size_t k = 0; k < order.size(); ++k) copy[k] = std::move(arr[static_cast<std::size_t>(order[k])]);
  arr = std::move(copy);
}

// Reorders the bonds of each slab into lane blocks followed by the rest in (i, j) order and sets
// slabs.blocks and slabs.blocks_end (see BondSlabs). Depends on the model only: the same order for any thread
// count.
void arrange_lane_blocks(ContinuumBonds& bonds, Index n_particles);

// Partitions the continuum bonds into slabs (see slab_partition), reordering them if needed, then
// arranges each slab into lane blocks (arrange_lane_blocks).
void slab_bonds(ContinuumBonds& bonds, Index n_particles);

}  // namespace dlsm
