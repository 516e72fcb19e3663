#include "dlsm/lattice/lattice.hpp"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <map>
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

std::string to_string(LatticeType t) { return t == LatticeType::kCubic2 ? "cubic2" : "bcc"; }

bool BodyShape::contains(const Vec3& x, double tol) const {
  for (int c = 0; c < 3; ++c)
    if (x[c] < lo[c] - tol || x[c] > hi[c] + tol) return false;
  for (const auto& h : cuts)
    if ((x - h.point).dot(h.normal) > tol) return false;
  return true;
}

std::vector<Vec3> lattice_points(const LatticeSpec& spec, const Vec3& origin, const Vec3& lo, const Vec3& hi) {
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
  const double est = double(nx1 - nx0 + 2) * double(ny1 - ny0 + 2) * double(nz1 - nz0 + 2) *
                     double(sublattices.size());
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
  double kdtree_get_pt(std::size_t idx, std::size_t dim) const { return pts[idx][static_cast<Eigen::Index>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3, std::size_t>;
}  // namespace

ContinuumBonds generate_bonds(const std::vector<Vec3>& x0, double bond_radius, double d) {
  ContinuumBonds b;
  const std::size_t n = x0.size();
  if (n == 0) return b;
  Cloud cloud{x0};
  Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const double r2 = bond_radius * bond_radius;
  std::vector<std::vector<Index>> nbrs(n);
#pragma omp parallel
  {
    std::vector<std::pair<std::size_t, double>> found;
    nanoflann::SearchParams params;
    params.sorted = false;
#pragma omp for schedule(dynamic, 1024)
    for (std::size_t i = 0; i < n; ++i) {
      found.clear();
      tree.radiusSearch(x0[i].data(), r2, found, params);
      auto& list = nbrs[i];
      for (const auto& [j, dist2] : found)
        if (j > i && dist2 > 1e-12 * d * d) list.push_back(static_cast<Index>(j));
      std::sort(list.begin(), list.end());
    }
  }
  // Deduplicate directions on a grid of 1e-6 d; a regular lattice has a handful.
  std::map<std::tuple<long, long, long>, std::uint16_t> dir_index;
  std::size_t total = 0;
  for (const auto& l : nbrs) total += l.size();
  b.i.reserve(total);
  b.j.reserve(total);
  b.dir.reserve(total);
  for (std::size_t i = 0; i < n; ++i) {
    for (Index j : nbrs[i]) {
      const Vec3 dx = x0[static_cast<std::size_t>(j)] - x0[i];
      const auto key = std::make_tuple(std::lround(dx.x() / d * 1e6), std::lround(dx.y() / d * 1e6),
                                       std::lround(dx.z() / d * 1e6));
      auto it = dir_index.find(key);
      if (it == dir_index.end()) {
        DLSM_CHECK(b.directions.size() < 65535, "more than 65535 distinct bond directions");
        it = dir_index.emplace(key, static_cast<std::uint16_t>(b.directions.size())).first;
        b.directions.push_back({dx.normalized(), dx.norm()});
      }
      b.i.push_back(static_cast<Index>(i));
      b.j.push_back(j);
      b.dir.push_back(it->second);
    }
  }
  b.law.assign(b.i.size(), 0);
  b.state.assign(b.i.size(), kIntact);
  b.color_begin = {0, b.i.size()};
  return b;
}

std::vector<std::size_t> color_order(const std::vector<Index>& bi, const std::vector<Index>& bj, Index n_particles,
                                     std::vector<std::size_t>& begin) {
  constexpr std::size_t kMaxColors = 128;
  std::vector<std::bitset<kMaxColors>> used(static_cast<std::size_t>(n_particles));
  const std::size_t m = bi.size();
  std::vector<std::uint8_t> color(m);
  std::size_t ncolors = 0;
  for (std::size_t e = 0; e < m; ++e) {
    auto& ui = used[static_cast<std::size_t>(bi[e])];
    auto& uj = used[static_cast<std::size_t>(bj[e])];
    const auto both = ui | uj;
    std::size_t c = 0;
    while (c < kMaxColors && both.test(c)) ++c;
    DLSM_CHECK(c < kMaxColors, "bond colouring needs more than 128 colours (a particle has > 64 bonds)");
    ui.set(c);
    uj.set(c);
    color[e] = static_cast<std::uint8_t>(c);
    ncolors = std::max(ncolors, c + 1);
  }
  // Stable counting sort by colour keeps the input order inside each colour.
  begin.assign(ncolors + 1, 0);
  for (std::size_t e = 0; e < m; ++e) ++begin[color[e] + 1];
  for (std::size_t c = 0; c < ncolors; ++c) begin[c + 1] += begin[c];
  std::vector<std::size_t> pos(begin.begin(), begin.end() - 1);
  std::vector<std::size_t> order(m);
  for (std::size_t e = 0; e < m; ++e) order[pos[color[e]]++] = e;
  if (m == 0) begin = {0, 0};
  return order;
}

void color_bonds(ContinuumBonds& b, Index n_particles) {
  const auto order = color_order(b.i, b.j, n_particles, b.color_begin);
  apply_order(b.i, order);
  apply_order(b.j, order);
  apply_order(b.dir, order);
  apply_order(b.law, order);
  apply_order(b.state, order);
}

}  // namespace dlsm
