#include "dlsm/lattice/lattice.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <nanoflann.hpp>
#include <tuple>

#include "dlsm/core/error.hpp"

namespace dlsm {

LatticeConstants lattice_constants(const LatticeSpec& s) {
  const double d = s.d;
  if (s.type == LatticeType::kCubic2) {
    // per particle: 3 face bonds of length d and 6 edge bonds of length sqrt(2) d -> 15 d^2 / d^3.
    return {15.0 / d, d * d * d, d * d, 0.25 * d, d * (1.0 + s.gap_threshold)};
  }
  // bcc: nearest neighbours touch (distance d), lattice constant a = 2d/sqrt(3); bcc II bonds the 8
  // nearest (d) and the 6 second neighbours (a). Two particles per cubic cell.
  const double a = 2.0 * d / std::sqrt(3.0);
  const double alpha = (4.0 * d * d + 3.0 * a * a) / (0.5 * a * a * a);
  return {alpha, 0.5 * a * a * a, a * a, 0.25 * d, d * (1.0 + s.gap_threshold)};
}

std::string to_string(LatticeType t) {
  return t == LatticeType::kCubic2 ? "cubic2" : "bcc";
}

bool BodyShape::contains(const Vec3& x, double tol) const {
  for (int c = 0; c < 3; ++c)
    if (x[c] < lo[c] - tol || x[c] > hi[c] + tol) return false;
  for (const auto& h : cuts)
    if ((x - h.point).dot(h.normal) > tol) return false;
  return true;
}

std::vector<Vec3> lattice_points(const LatticeSpec& spec, const Vec3& origin, const Vec3& lo,
                                 const Vec3& hi) {
  std::vector<Vec3> pts;
  std::vector<std::pair<double, double>> sublattices;  // (spacing, offset) per sublattice, same per axis
  if (spec.type == LatticeType::kCubic2) {
    sublattices = {{spec.d, 0.5 * spec.d}};
  } else {
    const double a = 2.0 * spec.d / std::sqrt(3.0);
    sublattices = {{a, 0.25 * a}, {a, 0.75 * a}};
  }
  const double spacing = sublattices[0].first;
  auto range = [&](int c, double off, long& i0, long& i1) {
    i0 = static_cast<long>(std::ceil((lo[c] - origin[c] - off) / spacing - 1e-9));
    i1 = static_cast<long>(std::floor((hi[c] - origin[c] - off) / spacing + 1e-9));
  };
  long nx0, nx1, ny0, ny1, nz0, nz1;
  range(0, sublattices[0].second, nx0, nx1);
  range(1, sublattices[0].second, ny0, ny1);
  range(2, sublattices[0].second, nz0, nz1);
  const double est =
      double(nx1 - nx0 + 2) * double(ny1 - ny0 + 2) * double(nz1 - nz0 + 2) * double(sublattices.size());
  if (est > 0) pts.reserve(static_cast<std::size_t>(est));
  // Interleave sublattices layer by layer in z so neighbours stay close in memory.
  for (long k = nz0 - 1; k <= nz1 + 1; ++k)
    for (const auto& [sp, off] : sublattices) {
      const double z = origin.z() + off + double(k) * sp;
      if (z < lo.z() - 1e-9 * sp || z > hi.z() + 1e-9 * sp) continue;
      for (long j = ny0 - 1; j <= ny1 + 1; ++j) {
        const double y = origin.y() + off + double(j) * sp;
        if (y < lo.y() - 1e-9 * sp || y > hi.y() + 1e-9 * sp) continue;
        for (long i = nx0 - 1; i <= nx1 + 1; ++i) {
          const double x = origin.x() + off + double(i) * sp;
          if (x < lo.x() - 1e-9 * sp || x > hi.x() + 1e-9 * sp) continue;
          pts.emplace_back(x, y, z);
        }
      }
    }
  return pts;
}

namespace {
struct Cloud {
  const std::vector<Vec3>& pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(std::size_t idx, std::size_t dim) const {
    return pts[idx][static_cast<Eigen::Index>(dim)];
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3, std::size_t>;

// Gives the heap's free memory back to the system (the build's large scratch arrays; glibc keeps it
// otherwise).
void release_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

using DirKey = std::tuple<long, long, long>;

// Bonds found for one chunk of consecutive particles: for each particle its count, then the j (> i, sorted)
// of all its bonds, each with a direction index into the chunk's own table (first-seen order).
struct BondChunk {
  std::vector<std::uint32_t> count;    // per particle of the chunk
  std::vector<Index> j;                // per bond
  std::vector<std::uint16_t> dir;      // per bond, index into keys/geometry
  std::vector<DirKey> keys;            // the chunk's distinct directions in first-seen order
  std::vector<BondGeometry> geometry;  // of the first bond seen with each of them
  bool too_many_directions = false;    // set instead of throwing inside the parallel region
};

}  // namespace

// The bonds are found chunk by chunk in parallel into exact-sized flat buffers (no per-particle vectors:
// those cost ~100 B a particle and fragment the heap), then copied in order into the flat lists. The
// result (order of the bonds, direction table and its order) is the one of a serial walk over i then j.
ContinuumBonds generate_bonds(const std::vector<Vec3>& x0, double bond_radius, double d) {
  ContinuumBonds b;
  const std::size_t n = x0.size();
  if (n == 0) return b;
  const double r2 = bond_radius * bond_radius;
  constexpr std::size_t kChunk = 4096;
  const std::size_t nchunks = (n + kChunk - 1) / kChunk;
  std::vector<BondChunk> chunks(nchunks);
  // Deduplicate directions on a grid of 1e-6 d; a regular lattice has a handful.
  auto key_of = [d](const Vec3& dx) {
    return std::make_tuple(std::lround(dx.x() / d * 1e6), std::lround(dx.y() / d * 1e6),
                           std::lround(dx.z() / d * 1e6));
  };
  {
    Cloud cloud{x0};
    Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
#pragma omp parallel
    {
      std::vector<std::pair<std::size_t, double>> found;
      std::vector<Index> js;
      std::vector<std::uint16_t> dirs;
      std::map<DirKey, std::uint16_t> local;
      nanoflann::SearchParams params;
      params.sorted = false;
#pragma omp for schedule(dynamic, 1)
      for (std::size_t c = 0; c < nchunks; ++c) {
        auto& ch = chunks[c];
        const std::size_t i0 = c * kChunk, i1 = std::min(n, i0 + kChunk);
        ch.count.resize(i1 - i0);
        js.clear();
        dirs.clear();
        local.clear();
        for (std::size_t i = i0; i < i1; ++i) {
          found.clear();
          tree.radiusSearch(x0[i].data(), r2, found, params);
          const std::size_t first = js.size();
          for (const auto& [j, dist2] : found)
            if (j > i && dist2 > 1e-12 * d * d) js.push_back(static_cast<Index>(j));
          std::sort(js.begin() + static_cast<std::ptrdiff_t>(first), js.end());
          ch.count[i - i0] = static_cast<std::uint32_t>(js.size() - first);
          for (std::size_t k = first; k < js.size(); ++k) {
            const Vec3 dx = x0[static_cast<std::size_t>(js[k])] - x0[i];
            const auto key = key_of(dx);
            auto it = local.find(key);
            if (it == local.end()) {
              if (ch.keys.size() >= 65535) {
                ch.too_many_directions = true;
                dirs.push_back(0);
                continue;
              }
              it = local.emplace(key, static_cast<std::uint16_t>(ch.keys.size())).first;
              ch.keys.push_back(key);
              ch.geometry.push_back({dx.normalized(), dx.norm()});
            }
            dirs.push_back(it->second);
          }
        }
        ch.j.assign(js.begin(), js.end());
        ch.dir.assign(dirs.begin(), dirs.end());
      }
    }
  }
  // Global direction table: merging the chunks' tables in chunk order keeps the global first-seen order.
  std::map<DirKey, std::uint16_t> dir_index;
  std::vector<std::vector<std::uint16_t>> remap(nchunks);
  std::vector<std::size_t> offset(nchunks + 1, 0);
  for (std::size_t c = 0; c < nchunks; ++c) {
    const auto& ch = chunks[c];
    DLSM_CHECK(!ch.too_many_directions, "more than 65535 distinct bond directions");
    for (std::size_t k = 0; k < ch.keys.size(); ++k) {
      auto it = dir_index.find(ch.keys[k]);
      if (it == dir_index.end()) {
        DLSM_CHECK(b.directions.size() < 65535, "more than 65535 distinct bond directions");
        it = dir_index.emplace(ch.keys[k], static_cast<std::uint16_t>(b.directions.size())).first;
        b.directions.push_back(ch.geometry[k]);
      }
      remap[c].push_back(it->second);
    }
    offset[c + 1] = offset[c] + ch.j.size();
  }
  const std::size_t total = offset[nchunks];
  DLSM_CHECK(total <= static_cast<std::size_t>(std::numeric_limits<Index>::max()),
             "more bonds than an index holds");
  b.i.resize(total);
  b.j.resize(total);
  b.dir.resize(total);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t c = 0; c < nchunks; ++c) {
    auto& ch = chunks[c];
    std::size_t e = offset[c];
    for (std::size_t k = 0; k < ch.count.size(); ++k)
      for (std::uint32_t m = 0; m < ch.count[k]; ++m) b.i[e++] = static_cast<Index>(c * kChunk + k);
    std::copy(ch.j.begin(), ch.j.end(), b.j.begin() + static_cast<std::ptrdiff_t>(offset[c]));
    for (std::size_t k = 0; k < ch.dir.size(); ++k) b.dir[offset[c] + k] = remap[c][ch.dir[k]];
    ch = BondChunk{};  // release the chunk's buffers as soon as they are copied
  }
  chunks = {};
  remap = {};
  // The chunks were allocated by the worker threads in their own malloc arenas, which glibc does not give
  // back to the system by itself: without this, ~25 B a particle stay resident for the rest of the run.
  release_free_memory();
  b.law.assign(total, 0);
  b.state.assign(total, kIntact);
  return b;
}

BondSlabs slab_partition(const std::vector<Index>& bi, const std::vector<Index>& bj, Index n_particles,
                         std::vector<std::uint32_t>& order) {
  const std::size_t m = bi.size();
  DLSM_CHECK(m <= std::numeric_limits<std::uint32_t>::max(), "more bonds than a 32-bit permutation holds");
  const auto n = static_cast<std::size_t>(n_particles);
  std::size_t width = kMinSlabWidth;
  for (std::size_t e = 0; e < m; ++e) {
    const auto a = static_cast<std::size_t>(std::min(bi[e], bj[e]));
    const auto c = static_cast<std::size_t>(std::max(bi[e], bj[e]));
    DLSM_CHECK(c < n, "bond to a particle index beyond the particle count");
    width = std::max(width, c - a);
  }
  auto round_up = [](std::size_t w) { return (w + kBlockLanes - 1) / kBlockLanes * kBlockLanes; };
  width = round_up(width);  // chunks of lanes never straddle slabs
  // Slabs of equal size, and a number of them divisible by 4: with a static schedule 1, 2 or 4 threads then
  // get the same work in both phases (39 slabs of which the last nearly empty left one of 2 threads idle
  // for ~10 % of each odd phase). Fewer, wider slabs are always valid.
  if (const std::size_t fit = n / width; fit >= 8) {
    const std::size_t nslabs = fit / 4 * 4;
    width = std::max(width, round_up((n + nslabs - 1) / nslabs));
  }
  BondSlabs sl;
  sl.width = width;
  const std::size_t nslabs = std::max<std::size_t>(1, (n + width - 1) / width);
  sl.begin.assign(nslabs + 1, 0);
  bool sorted = true;
  std::size_t prev = 0;
  for (std::size_t e = 0; e < m; ++e) {
    const std::size_t s = static_cast<std::size_t>(std::min(bi[e], bj[e])) / width;
    sorted = sorted && s >= prev;
    prev = s;
    ++sl.begin[s + 1];
  }
  for (std::size_t s = 0; s < nslabs; ++s) sl.begin[s + 1] += sl.begin[s];
  order.clear();
  if (!sorted) {  // stable counting sort by slab
    std::vector<std::size_t> pos(sl.begin.begin(), sl.begin.end() - 1);
    order.resize(m);
    for (std::size_t e = 0; e < m; ++e)
      order[pos[static_cast<std::size_t>(std::min(bi[e], bj[e])) / width]++] = static_cast<std::uint32_t>(e);
  }
  return sl;
}

namespace {

void apply_bond_order(ContinuumBonds& b, std::vector<std::uint32_t>& order) {
  if (order.empty()) return;
  apply_order(b.i, order);
  apply_order(b.j, order);
  apply_order(b.dir, order);
  apply_order(b.law, order);
  apply_order(b.state, order);
  order = {};
  release_free_memory();
}

// Lane-block order of the bonds [e0, e1) of one slab (particles [first, last) of n), as bond indices, and
// the blocks' descriptors; sets *blocks_end to the first bond after the blocks. Needs the slab's bonds sorted
// by i with i < j (generated bonds, and any subset of them, are); otherwise the order is unchanged and there
// are no blocks. A block needs at least kMinLanes bonds (fewer are cheaper bond by bond).
void lane_block_order(const ContinuumBonds& b, std::size_t e0, std::size_t e1, std::size_t first,
                      std::size_t last, std::size_t n, std::vector<std::uint32_t>& order,
                      std::vector<LaneBlockInfo>& blocks, std::size_t* blocks_end) {
  constexpr int kMinLanes = 2;
  order.clear();
  blocks.clear();
  bool sorted = true;
  for (std::size_t e = e0; e < e1 && sorted; ++e) {
    const auto i = static_cast<std::size_t>(b.i[e]);
    sorted = b.i[e] < b.j[e] && i >= first && i < last && (e == e0 || b.i[e - 1] <= b.i[e]);
  }
  std::vector<char> used(e1 - e0, 0);
  if (sorted && last > first) {
    std::vector<std::size_t> run(last - first + 1, 0);  // bonds of particle first + k: [run[k], run[k+1])
    for (std::size_t e = e0; e < e1; ++e) ++run[static_cast<std::size_t>(b.i[e]) - first + 1];
    for (std::size_t k = 0; k + 1 < run.size(); ++k) run[k + 1] += run[k];
    struct Block {
      Index off;
      std::uint8_t mask;
      std::array<std::size_t, kBlockLanes> lane;
    };
    std::vector<Block> chunk;
    for (std::size_t c = first; c + kBlockLanes <= last; c += kBlockLanes) {
      chunk.clear();
      // Every unused bond of lane l0 seeds a block with the same bond of the later lanes (an earlier lane
      // with the same bond would have taken it already).
      for (std::size_t l0 = 0; l0 < kBlockLanes; ++l0) {
        for (std::size_t a = e0 + run[c + l0 - first]; a < e0 + run[c + l0 - first + 1]; ++a) {
          if (used[a - e0]) continue;
          const Index off = b.j[a] - b.i[a];
          if (c + kBlockLanes - 1 + static_cast<std::size_t>(off) >= n) continue;  // every lane's j exists
          Block blk{off, static_cast<std::uint8_t>(1u << l0), {}};
          blk.lane[l0] = a;
          for (std::size_t l = l0 + 1; l < kBlockLanes; ++l) {
            const std::size_t k = c + l - first;
            for (std::size_t e = e0 + run[k]; e < e0 + run[k + 1]; ++e)
              if (!used[e - e0] && b.dir[e] == b.dir[a] && b.law[e] == b.law[a] && b.j[e] - b.i[e] == off) {
                blk.lane[l] = e;
                blk.mask = static_cast<std::uint8_t>(blk.mask | (1u << l));
                break;
              }
          }
          if (std::popcount(static_cast<unsigned>(blk.mask)) < kMinLanes) continue;
          for (std::size_t l = 0; l < kBlockLanes; ++l)
            if (blk.mask & (1u << l)) used[blk.lane[l] - e0] = 1;
          chunk.push_back(blk);
        }
      }
      // Blocks whose far ends overlap (offsets a few indices apart, e.g. j = i + n_x - 1, i + n_x, i + n_x +
      // 1) are not run back to back: a block's vector loads of the far ends would otherwise wait for the
      // previous block's overlapping, still uncommitted vector stores (failed store-to-load forwarding).
      std::stable_sort(chunk.begin(), chunk.end(), [](const Block& x, const Block& y) {
        return std::make_pair(x.off % 3, x.off) < std::make_pair(y.off % 3, y.off);
      });
      for (const Block& blk : chunk) {
        std::size_t any = 0;
        for (std::size_t l = 0; l < kBlockLanes; ++l)
          if (blk.mask & (1u << l)) {
            any = blk.lane[l];
            order.push_back(static_cast<std::uint32_t>(blk.lane[l]));
          }
        blocks.push_back({static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(blk.off), b.dir[any],
                          b.law[any], blk.mask});
      }
    }
  }
  *blocks_end = e0 + order.size();
  for (std::size_t e = e0; e < e1; ++e)
    if (!used[e - e0]) order.push_back(static_cast<std::uint32_t>(e));
}

// arr[e0 + k] = old arr[order[k]] for the slab's range, through a scratch buffer of the slab's size.
template <class T>
void permute_range(std::vector<T>& arr, std::size_t e0, const std::vector<std::uint32_t>& order,
                   std::vector<T>& scratch) {
  scratch.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = arr[order[k]];
  std::copy(scratch.begin(), scratch.end(), arr.begin() + static_cast<std::ptrdiff_t>(e0));
}

}  // namespace

void arrange_lane_blocks(ContinuumBonds& b, Index n_particles) {
  auto& sl = b.slabs;
  const auto n = static_cast<std::size_t>(n_particles);
  DLSM_CHECK(sl.width % kBlockLanes == 0, "slab width is not a multiple of the block lanes");
  sl.blocks_end.assign(sl.count(), 0);
  sl.blocks.assign(sl.count(), {});
  // A permutation stays inside its slab, so the slabs are rearranged independently, in place.
#pragma omp parallel
  {
    std::vector<std::uint32_t> order;
    std::vector<Index> si;
    std::vector<std::uint16_t> sd;
    std::vector<std::uint8_t> s8;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t s = 0; s < sl.count(); ++s) {
      const std::size_t e0 = sl.begin[s], e1 = sl.begin[s + 1];
      const std::size_t first = std::min(n, s * sl.width), last = std::min(n, first + sl.width);
      lane_block_order(b, e0, e1, first, last, n, order, sl.blocks[s], &sl.blocks_end[s]);
      sl.blocks[s].shrink_to_fit();
      permute_range(b.i, e0, order, si);
      permute_range(b.j, e0, order, si);
      permute_range(b.dir, e0, order, sd);
      permute_range(b.law, e0, order, s8);
      permute_range(b.state, e0, order, s8);
    }
  }
  release_free_memory();  // the worker threads' scratch would otherwise stay resident in their arenas
}

void slab_bonds(ContinuumBonds& b, Index n_particles) {
  std::vector<std::uint32_t> order;
  b.slabs = slab_partition(b.i, b.j, n_particles, order);
  apply_bond_order(b, order);
  arrange_lane_blocks(b, n_particles);
}

}  // namespace dlsm
