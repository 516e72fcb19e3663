#include "dlsm/joints/cutting.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace dlsm::joints {

namespace {

// A triangle prepared for the tests: vertex D, edges DE and DF, unit normal n^D and twice its area.
struct Prepared {
  Vec3 d, de, df, n;
  double s2;  // |DE x DF| = 2 S^DEF
};

Prepared prepare(const Triangle& t) {
  Prepared p{t.a, t.b - t.a, t.c - t.a, Vec3::Zero(), 0.0};
  const Vec3 cr = p.de.cross(p.df);
  p.s2 = cr.norm();
  p.n = cr / p.s2;  // Eq. 12
  return p;
}

int sign(double x) {
  return (x > 0) - (x < 0);
}

// The algorithm of Eqs. 13-22 for one bond AB and one prepared, non-degenerate triangle.
CutTest classify(const Vec3& a, const Vec3& b, const Prepared& t, double zero_tol, double area_tol) {
  const Vec3 da = a - t.d, db = b - t.d, ab = b - a;
  double dist_a = t.n.dot(da);  // Eq. 13
  double dist_b = t.n.dot(db);  // Eq. 14
  const double tol = zero_tol * ab.norm();
  if (!std::isfinite(dist_a) || !std::isfinite(dist_b) || !std::isfinite(tol)) return CutTest::kNonFinite;
  const bool zero_a = std::abs(dist_a) <= tol, zero_b = std::abs(dist_b) <= tol;
  if (zero_a && zero_b) return CutTest::kOnPlane;
  if (zero_a) dist_a = 0;
  if (zero_b) dist_b = 0;
  // Signs rather than the product d^A d^B, which could underflow to 0 for tiny bonds.
  const int s = sign(dist_a) * sign(dist_b);
  if (s > 0) return CutTest::kSameSide;
  double frac = 0;  // |AC| / |AB|, Eq. 16
  if (s == 0) {
    const double dist_m = t.n.dot(0.5 * (da + db));  // Eq. 15, M = (A + B) / 2
    if (dist_m < 0) return CutTest::kMidpointNegative;
    frac = zero_a ? 0.0 : 1.0;
  } else {
    frac = dist_a / (dist_a - dist_b);
  }
  // C relative to D (Eq. 17), for precision far from the origin.
  const Vec3 dc = da + frac * ab;
  const Vec3 ec = dc - t.de, fc = dc - t.df, ef = t.df - t.de;
  const double sum2 = t.de.cross(dc).norm() + ef.cross(ec).norm() + t.df.cross(fc).norm();  // Eqs. 19-21
  if (sum2 > t.s2 * (1.0 + area_tol)) return CutTest::kOutside;                             // Eq. 22
  return CutTest::kCut;
}

constexpr std::int32_t kNone = std::numeric_limits<std::int32_t>::max();

// Uniform grid over the region where triangles and bonds overlap. Each cell lists, in increasing global
// order, the triangles that overlap it when it is padded (bounding box, plane and edge tests of the
// separating-axis theorem). Cells are about one bond long: a bond's box then spans a few cells, and many
// small triangles (a DFN) share each cell with few others.
// Any crossing point C of a bond with a triangle lies in a cell that lists the triangle and that the bond's
// bounding box overlaps, so querying those cells finds every candidate. C lies on its bond, so the
// tolerances are carried by the triangle pad (`pad`, which grows with the triangles' size); a bond is
// queried with its own small pad (`query_pad`): a huge triangle must not make every bond visit every cell.
class Grid {
 public:
  Grid(const std::vector<Prepared>& tris, const Vec3& lo, const Vec3& hi, double bond_length, double pad,
       double query_pad, int threads)
      : lo_(lo), pad_(pad), query_pad_(query_pad) {
    const Vec3 ext = (hi - lo).cwiseMax(Vec3::Constant(1e-300));
    constexpr double kMaxCells = 1 << 21;
    constexpr double kMaxBoxCells = 5e7;  // budget of (triangle bbox x cells) visits when registering
    double h = std::max(bond_length, ext.maxCoeff() / 256.0);
    for (int iter = 0; iter < 200; ++iter) {
      set_dims(ext, h);
      const double cells = static_cast<double>(dims_[0]) * dims_[1] * dims_[2];
      if (cells > kMaxCells) {
        h *= 1.01 * std::cbrt(cells / kMaxCells);
        continue;
      }
      double visits = 0;
      for (const Prepared& t : tris) visits += static_cast<double>(range_count(bbox_lo(t), bbox_hi(t)));
      if (visits > kMaxBoxCells && cells > 1) {
        h *= 1.26;  // halves the cell count
        continue;
      }
      break;
    }
    // Two passes (count, fill) into compressed rows, each in parallel over slabs of z layers: a cell belongs
    // to one slab, whose thread visits the triangles in increasing id, so the lists are those of a serial
    // pass whatever the number of threads.
    const std::size_t ncell = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
    offsets_.assign(ncell + 1, 0);
    const int slabs = std::min(dims_[2], 4 * std::max(threads, 1));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int s = 0; s < slabs; ++s)
      for_each_registration(tris, slab_begin(s, slabs), slab_begin(s + 1, slabs),
                            [&](std::size_t cell, std::int32_t) { ++offsets_[cell + 1]; });
    for (std::size_t c = 0; c < ncell; ++c) offsets_[c + 1] += offsets_[c];
    ids_.resize(offsets_[ncell]);
    std::vector<std::size_t> fill(offsets_.begin(), offsets_.end() - 1);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int s = 0; s < slabs; ++s)
      for_each_registration(tris, slab_begin(s, slabs), slab_begin(s + 1, slabs),
                            [&](std::size_t cell, std::int32_t id) { ids_[fill[cell]++] = id; });
  }

  // First (lowest id) triangle that cuts bond AB, kNone if none.
  template <class Test>
  std::int32_t first_cut(const Vec3& a, const Vec3& b, Test&& cuts) const {
    const Vec3 blo = a.cwiseMin(b) - Vec3::Constant(query_pad_);
    const Vec3 bhi = a.cwiseMax(b) + Vec3::Constant(query_pad_);
    std::array<int, 3> i0{}, i1{};
    if (!cell_range(blo, bhi, i0, i1)) return kNone;
    std::int32_t best = kNone;
    // Lists are sorted: in each cell stop at the first cut or at the best found so far, so the result is the
    // global first whichever cell holds it.
    for (int z = i0[2]; z <= i1[2]; ++z)
      for (int y = i0[1]; y <= i1[1]; ++y)
        for (int x = i0[0]; x <= i1[0]; ++x) {
          const std::size_t c = cell_index(x, y, z);
          for (std::size_t k = offsets_[c]; k < offsets_[c + 1]; ++k) {
            const std::int32_t id = ids_[k];
            if (id >= best) break;
            if (cuts(id)) {
              best = id;
              break;
            }
          }
        }
    return best;
  }

 private:
  void set_dims(const Vec3& ext, double h) {
    for (int k = 0; k < 3; ++k) {
      const double n = std::clamp(std::ceil(ext[k] / h), 1.0, 1e6);
      dims_[k] = static_cast<int>(n);
      cell_[k] = ext[k] / n;
    }
  }
  Vec3 bbox_lo(const Prepared& t) const {
    return t.d.cwiseMin(t.d + t.de).cwiseMin(t.d + t.df) - Vec3::Constant(pad_);
  }
  Vec3 bbox_hi(const Prepared& t) const {
    return t.d.cwiseMax(t.d + t.de).cwiseMax(t.d + t.df) + Vec3::Constant(pad_);
  }
  // Clamped cell index range of a box; false if the box misses the grid.
  bool cell_range(const Vec3& blo, const Vec3& bhi, std::array<int, 3>& i0, std::array<int, 3>& i1) const {
    for (int k = 0; k < 3; ++k) {
      const double f0 = std::floor((blo[k] - lo_[k]) / cell_[k]);
      const double f1 = std::floor((bhi[k] - lo_[k]) / cell_[k]);
      if (!(f1 >= 0) || !(f0 < dims_[k])) return false;  // also rejects NaN
      i0[k] = static_cast<int>(std::max(f0, 0.0));
      i1[k] = static_cast<int>(std::min(f1, static_cast<double>(dims_[k] - 1)));
    }
    return true;
  }
  std::size_t range_count(const Vec3& blo, const Vec3& bhi) const {
    std::array<int, 3> i0{}, i1{};
    if (!cell_range(blo, bhi, i0, i1)) return 0;
    return static_cast<std::size_t>(i1[0] - i0[0] + 1) * (i1[1] - i0[1] + 1) * (i1[2] - i0[2] + 1);
  }
  std::size_t cell_index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x;
  }
  int slab_begin(int s, int slabs) const {
    return static_cast<int>(static_cast<long long>(dims_[2]) * s / slabs);
  }
  // Calls f(cell, id) for every registration of the cells with z in [z0, z1), in increasing id per cell.
  template <class F>
  void for_each_registration(const std::vector<Prepared>& tris, int z0, int z1, F&& f) const {
    const Vec3 half = 0.5 * cell_;
    const Vec3 padded = half + Vec3::Constant(pad_);
    for (std::size_t id = 0; id < tris.size(); ++id) {
      const Prepared& t = tris[id];
      std::array<int, 3> i0{}, i1{};
      if (!cell_range(bbox_lo(t), bbox_hi(t), i0, i1)) continue;
      i0[2] = std::max(i0[2], z0);
      i1[2] = std::min(i1[2], z1 - 1);
      // Plane-box overlap: |n . (centre - D)| <= projected half extent of the cell (+ pad).
      const double r = half.dot(t.n.cwiseAbs()) + pad_;
      const std::array<Vec3, 3> edges{t.de, Vec3(t.df - t.de), Vec3(-t.df)};
      for (int z = i0[2]; z <= i1[2]; ++z)
        for (int y = i0[1]; y <= i1[1]; ++y)
          for (int x = i0[0]; x <= i1[0]; ++x) {
            const Vec3 centre = lo_ + Vec3(x + 0.5, y + 0.5, z + 0.5).cwiseProduct(cell_);
            if (std::abs(t.n.dot(centre - t.d)) > r) continue;
            if (!edges_overlap(t.d - centre, edges, padded)) continue;
            f(cell_index(x, y, z), static_cast<std::int32_t>(id));
          }
    }
  }

  // The nine edge x axis tests of the separating-axis theorem for a triangle and a box (Akenine-Moller
  // 2001); the box axes and the triangle's normal are tested by the caller. `d` is the first vertex relative
  // to the box centre, `e` the box's half extents (here padded, so the test stays conservative). Skipping
  // the cells these tests separate only drops candidates that cannot be cut: results are unchanged.
  static bool edges_overlap(const Vec3& d, const std::array<Vec3, 3>& edges, const Vec3& e) {
    const Vec3 v[3] = {d, d + edges[0], d - edges[2]};
    for (const Vec3& f : edges) {
      // Axes e_x x f, e_y x f, e_z x f: projections and the box's projected radius.
      const double px[3] = {f.y() * v[0].z() - f.z() * v[0].y(), f.y() * v[1].z() - f.z() * v[1].y(),
                            f.y() * v[2].z() - f.z() * v[2].y()};
      const double py[3] = {f.z() * v[0].x() - f.x() * v[0].z(), f.z() * v[1].x() - f.x() * v[1].z(),
                            f.z() * v[2].x() - f.x() * v[2].z()};
      const double pz[3] = {f.x() * v[0].y() - f.y() * v[0].x(), f.x() * v[1].y() - f.y() * v[1].x(),
                            f.x() * v[2].y() - f.y() * v[2].x()};
      const double rx = e.y() * std::abs(f.z()) + e.z() * std::abs(f.y());
      const double ry = e.x() * std::abs(f.z()) + e.z() * std::abs(f.x());
      const double rz = e.x() * std::abs(f.y()) + e.y() * std::abs(f.x());
      if (separated(px, rx) || separated(py, ry) || separated(pz, rz)) return false;
    }
    return true;
  }
  static bool separated(const double (&p)[3], double r) {
    return std::min({p[0], p[1], p[2]}) > r || std::max({p[0], p[1], p[2]}) < -r;
  }

  Vec3 lo_;
  Vec3 cell_ = Vec3::Ones();
  std::array<int, 3> dims_{1, 1, 1};
  double pad_;
  double query_pad_;
  std::vector<std::size_t> offsets_;
  std::vector<std::int32_t> ids_;
};

constexpr double kPoolAbove = 0.005;  // share of a surface's area that Eq. 23 may lose to narrow triangles

// Mean length of the bonds with finite ends (0 if none): the lattice's resolution for representative_areas.
double mean_bond_length(const std::vector<Vec3>& x0, const std::vector<Index>& bi,
                        const std::vector<Index>& bj) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t e = 0; e < bi.size(); ++e) {
    const Vec3& a = x0[bi[e]];
    const Vec3& b = x0[bj[e]];
    if (!a.allFinite() || !b.allFinite()) continue;
    sum += (b - a).norm();
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

// A^D of the bonds of each triangle (indexed like `tris`), and each surface's report of how its area was
// spread. Eq. 23, A^D = S^DEF / n^TC, is exact in sum when every triangle cuts a bond, and it is kept
// unchanged for every surface where that holds (planes, sets, coarse meshes: the results of the paper's
// examples). A triangle narrower than the lattice (inradius 2 S / perimeter below half the mean bond length)
// can fall between the crossing points by chance and lose its area. On a surface where such triangles that
// cut no bond hold more than kPoolAbove of its area, the area of all its narrow triangles is pooled and
// spread evenly over the bonds they cut (over all the surface's bonds if they cut none). Below kPoolAbove
// Eq. 23 is kept, so that a sliver on a large surface changes nothing (the corner of one plane of
// examples/jointed_slope's set, 2.3 cm^2 in the model, lost 3 % and is pooled). A small disc or polygon,
// whose fan triangles are all narrow, then has A^D = its area / its bond count, and sum A^D = its area (to
// kPoolAbove by construction). A wide triangle that cuts no bond lies where the model has no particles
// (between bodies, or beyond a body's faces): its area stays unrepresented
// (CutResult::JointReport::lost_area).
std::vector<double> representative_areas(const std::vector<Prepared>& tris,
                                         const std::vector<std::pair<std::int32_t, std::int32_t>>& owner,
                                         const std::vector<std::int32_t>& ntc, double bond_length,
                                         CutResult& res) {
  std::vector<double> ad(tris.size(), 0.0);
  for (std::size_t id = 0; id < tris.size(); ++id)
    if (ntc[id] > 0) ad[id] = 0.5 * tris[id].s2 / ntc[id];
  auto narrow = [&](const Prepared& t) {
    const double perimeter = t.de.norm() + t.df.norm() + (t.df - t.de).norm();
    return t.s2 / perimeter < 0.5 * bond_length;
  };
  // Triangles are in (surface, triangle) order: one run of ids per surface.
  for (std::size_t begin = 0, end = 0; begin < tris.size(); begin = end) {
    const std::int32_t s = owner[begin].first;
    end = begin;
    while (end < tris.size() && owner[end].first == s) ++end;
    CutResult::JointReport& rep = res.joints[static_cast<std::size_t>(s)];
    double surface_area = 0, narrow_lost = 0;
    for (std::size_t id = begin; id < end; ++id) {
      surface_area += 0.5 * tris[id].s2;
      if (ntc[id] == 0 && narrow(tris[id])) narrow_lost += 0.5 * tris[id].s2;
    }
    const bool pool = narrow_lost > kPoolAbove * surface_area;
    double pooled_area = 0;
    std::int64_t pooled_bonds = 0, all_bonds = 0;
    for (std::size_t id = begin; id < end; ++id) {
      all_bonds += ntc[id];
      if (!pool || !narrow(tris[id])) continue;
      pooled_area += 0.5 * tris[id].s2;
      pooled_bonds += ntc[id];
      ++rep.pooled_triangles;
    }
    const bool to_all = pool && pooled_bonds == 0;
    for (std::size_t id = begin; id < end; ++id) {
      const bool pooled = pool && narrow(tris[id]);
      if (to_all && all_bonds > 0 && ntc[id] > 0) ad[id] += pooled_area / static_cast<double>(all_bonds);
      if (pooled && pooled_bonds > 0 && ntc[id] > 0) ad[id] = pooled_area / static_cast<double>(pooled_bonds);
      if (ntc[id] == 0 && (!pooled || all_bonds == 0)) rep.lost_area += 0.5 * tris[id].s2;
    }
  }
  return ad;
}

// Where two faces of one surface meet at an edge (the faces of a wedge given as one mesh), a bond between
// two particles outside the block can cross both faces close to the edge: it cuts through the block's corner
// and joins the rock around it to itself. Eq. 23 would count it in n^TC of the first face and give it a
// share of that face's area, which the face's bonds that really join the block to the rock then lack (3.4:
// 78 of 1790 bonds at d = 0.1 m, unequally on the three faces, so that the in-situ pre-load did not balance
// on the wedge: 0.26 W sideways). Such a bond is left uncut when its two ends are also joined around the
// edge: a particle bonded to both by bonds that no triangle cuts. Where two planes of one surface cross
// instead of ending at the line, every path around the line crosses one of them, no such particle exists
// and the bond stays cut. Only triangles of the same surface count: two fractures of a network, or two
// planes of a set, are separate surfaces whose crossings are cracks that cross (a bond through two of them
// is cut, as one through one near its rim is). A second crossing is one by a triangle of another plane
// (normals apart by more than kSameCrossing), which may be at the same point (the bond through the edge
// line), or at a point more than kSameCrossing |AB| away; a bond through an edge shared by two triangles of
// one plane (a disc's fan) crosses once.
constexpr double kSameCrossing = 1e-6;

template <class Find, class Cuts>
void keep_bonds_around_edges(const std::vector<Vec3>& x0, const std::vector<Index>& bi,
                             const std::vector<Index>& bj, const std::vector<Prepared>& tris,
                             const std::vector<std::pair<std::int32_t, std::int32_t>>& owner, int threads,
                             std::vector<std::int32_t>& first, Find&& find, Cuts&& cuts, CutResult& res) {
  const std::size_t nb = first.size();
  auto fraction = [&](std::ptrdiff_t e, std::int32_t id) {
    const Prepared& t = tris[static_cast<std::size_t>(id)];
    const Vec3& a = x0[bi[e]];
    return t.n.dot(t.d - a) / t.n.dot(x0[bj[e]] - a);
  };
  // Only a surface with triangles in two planes or more has edges where faces meet (a fracture of a
  // network, a plane of a set: none, and the pass costs them nothing).
  std::vector<std::uint8_t> folded(res.joints.size(), 0);
  std::vector<Vec3> plane_normal(res.joints.size(), Vec3::Zero());
  for (std::size_t id = 0; id < tris.size(); ++id) {
    const auto sf = static_cast<std::size_t>(owner[id].first);
    if (plane_normal[sf].isZero())
      plane_normal[sf] = tris[id].n;
    else if (std::abs(tris[id].n.dot(plane_normal[sf])) < 1.0 - kSameCrossing)
      folded[sf] = 1;
  }
  std::vector<std::uint8_t> twice(nb, 0);
  const auto nbi = static_cast<std::ptrdiff_t>(nb);
#pragma omp parallel for schedule(dynamic, 1024) num_threads(threads)
  for (std::ptrdiff_t e = 0; e < nbi; ++e) {
    if (first[e] == kNone ||
        !folded[static_cast<std::size_t>(owner[static_cast<std::size_t>(first[e])].first)])
      continue;
    const std::int32_t id1 = first[e];
    const double f1 = fraction(e, id1);
    const Vec3& n1 = tris[static_cast<std::size_t>(id1)].n;
    const std::int32_t surface = owner[static_cast<std::size_t>(id1)].first;
    twice[e] = find(e, [&](std::int32_t id) {
                 if (id == id1 || owner[static_cast<std::size_t>(id)].first != surface) return false;
                 if (!cuts(e, id)) return false;
                 const double cos = std::abs(tris[static_cast<std::size_t>(id)].n.dot(n1));
                 return cos < 1.0 - kSameCrossing || std::abs(fraction(e, id) - f1) > kSameCrossing;
               }) != kNone;
  }
  std::vector<std::size_t> candidates;
  for (std::size_t e = 0; e < nb; ++e)
    if (twice[e]) candidates.push_back(e);
  if (candidates.empty()) return;
  // The uncut neighbours of the candidates' ends only (a DFN model may have 1e7 bonds).
  std::vector<std::int32_t> slot(x0.size(), -1);
  std::int32_t slots = 0;
  for (const std::size_t e : candidates)
    for (const Index p : {bi[e], bj[e]})
      if (slot[static_cast<std::size_t>(p)] < 0) slot[static_cast<std::size_t>(p)] = slots++;
  std::vector<std::vector<Index>> around(static_cast<std::size_t>(slots));
  for (std::size_t e = 0; e < nb; ++e) {
    if (first[e] != kNone) continue;
    if (const auto s = slot[static_cast<std::size_t>(bi[e])]; s >= 0)
      around[static_cast<std::size_t>(s)].push_back(bj[e]);
    if (const auto s = slot[static_cast<std::size_t>(bj[e])]; s >= 0)
      around[static_cast<std::size_t>(s)].push_back(bi[e]);
  }
  for (auto& a : around) std::sort(a.begin(), a.end());
  auto around_of = [&](Index p) -> std::vector<Index>& {
    return around[static_cast<std::size_t>(slot[static_cast<std::size_t>(p)])];
  };
  auto joined = [&](std::size_t e) {
    const auto &na = around_of(bi[e]), &nb_ = around_of(bj[e]);
    for (auto p = na.begin(), q = nb_.begin(); p != na.end() && q != nb_.end();) {
      if (*p < *q)
        ++p;
      else if (*q < *p)
        ++q;
      else
        return true;
    }
    return false;
  };
  // In passes, each deciding from the previous one's bonds, until none is left uncut: two such bonds can
  // be each other's way around the edge (3.4 at d = 0.1 m needs two passes).
  for (std::vector<std::size_t> keep;; keep.clear()) {
    for (const std::size_t e : candidates)
      if (first[e] != kNone && joined(e)) keep.push_back(e);
    if (keep.empty()) break;
    for (const std::size_t e : keep) {
      ++res.joints[static_cast<std::size_t>(owner[static_cast<std::size_t>(first[e])].first)]
            .kept_around_edges;
      first[e] = kNone;
      for (const auto& [p, q] : {std::pair{bi[e], bj[e]}, std::pair{bj[e], bi[e]}}) {
        auto& a = around_of(p);
        a.insert(std::upper_bound(a.begin(), a.end(), q), q);
      }
    }
  }
}
}  // namespace

std::size_t CutResult::bonds_cut() const {
  return static_cast<std::size_t>(
      std::count_if(joint.begin(), joint.end(), [](std::int32_t j) { return j >= 0; }));
}

CutTest test_bond_triangle(const Vec3& a, const Vec3& b, const Triangle& t, const CutOptions& options) {
  if (is_degenerate(t)) return CutTest::kDegenerateTriangle;
  return classify(a, b, prepare(t), options.zero_tolerance, options.area_tolerance);
}

// Long (~135 lines) because it is one pipeline over shared indices: triangle preparation, the spatial
// index, the parallel bond pass, and the per-surface sums in a fixed order; each step is a few lines of
// loop over the previous one's arrays.
CutResult cut_bonds(const std::vector<Vec3>& x0, const std::vector<Index>& bi, const std::vector<Index>& bj,
                    const std::vector<JointSurface>& joints, const CutOptions& options) {
  if (bi.size() != bj.size())
    throw std::invalid_argument(
        fmt::format("cut_bonds: bi has {} bonds and bj has {}", bi.size(), bj.size()));
  const std::size_t nb = bi.size();
  for (std::size_t e = 0; e < nb; ++e)
    if (bi[e] < 0 || bj[e] < 0 || static_cast<std::size_t>(bi[e]) >= x0.size() ||
        static_cast<std::size_t>(bj[e]) >= x0.size())
      throw std::invalid_argument(fmt::format(
          "cut_bonds: bond {} joins particles {} and {}, but there are {}", e, bi[e], bj[e], x0.size()));

  CutResult res;
  res.joint.assign(nb, -1);
  res.triangle.assign(nb, -1);
  res.normal.assign(nb, Vec3::Zero());
  res.area.assign(nb, 0.0);
  res.crossing.assign(nb, 0.0);
  res.joints.resize(joints.size());
  res.bonds_per_triangle_count.resize(joints.size());

  // Non-degenerate triangles in (joint, triangle) order; `owner` maps a global id back.
  std::vector<Prepared> tris;
  std::vector<std::pair<std::int32_t, std::int32_t>> owner;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const JointSurface& js = joints[j];
    CutResult::JointReport& rep = res.joints[j];
    rep.name = js.name;
    rep.triangles = js.triangles.size();
    res.bonds_per_triangle_count[j].assign(js.triangles.size(), 0);
    for (std::size_t k = 0; k < js.triangles.size(); ++k) {
      if (is_degenerate(js.triangles[k])) {
        ++rep.degenerate_triangles;
        continue;
      }
      tris.push_back(prepare(js.triangles[k]));
      owner.emplace_back(static_cast<std::int32_t>(j), static_cast<std::int32_t>(k));
      rep.triangle_area += 0.5 * tris.back().s2;
    }
    if (rep.degenerate_triangles > 0)
      res.warnings.push_back(
          fmt::format("joint '{}': {} degenerate triangles ignored", js.name, rep.degenerate_triangles));
  }
  if (tris.size() >= static_cast<std::size_t>(kNone))
    throw std::invalid_argument(fmt::format("cut_bonds: {} triangles, limit {}", tris.size(), kNone - 1));

  const double zt = options.zero_tolerance, at = options.area_tolerance;
  std::vector<std::int32_t> first(nb, kNone);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const auto nbi = static_cast<std::ptrdiff_t>(nb);

  // The lowest-id triangle t for which pred(t) holds among those that may cut bond e (kNone if none): the
  // spatial index, or every triangle when it is off (the reference for tests).
  std::optional<Grid> grid;
  if (!tris.empty() && nb > 0 && options.use_spatial_index) {
    // Grid region: triangle bounding box intersected with the bond bounding box, each with its pad.
    Vec3 tlo = Vec3::Constant(kInf), thi = Vec3::Constant(-kInf);
    double longest_edge = 0;
    for (const Prepared& t : tris) {
      for (const Vec3& p : {t.d, Vec3(t.d + t.de), Vec3(t.d + t.df)}) {
        tlo = tlo.cwiseMin(p);
        thi = thi.cwiseMax(p);
      }
      longest_edge = std::max({longest_edge, t.de.norm(), t.df.norm(), (t.df - t.de).norm()});
    }
    Vec3 blo = Vec3::Constant(kInf), bhi = Vec3::Constant(-kInf);
    double length_sum = 0, longest_bond = 0;
    std::size_t finite_bonds = 0;
    for (std::size_t e = 0; e < nb; ++e) {
      const Vec3& a = x0[bi[e]];
      const Vec3& b = x0[bj[e]];
      if (!a.allFinite() || !b.allFinite()) continue;
      blo = blo.cwiseMin(a).cwiseMin(b);
      bhi = bhi.cwiseMax(a).cwiseMax(b);
      const double l = (b - a).norm();
      length_sum += l;
      longest_bond = std::max(longest_bond, l);
      ++finite_bonds;
    }
    // The pad covers the tolerances: C may sit ~zero_tolerance * |AB| off the plane and an area_tolerance
    // outside the triangle. 1e-6 of the relevant lengths is far above both and far below any cell.
    const double scale = std::max(longest_edge + longest_bond, (thi - tlo).norm());
    const double pad = (1e-6 + 10.0 * std::max(zt, at)) * (longest_edge + longest_bond) + 1e-12 * scale;
    const double query_pad = 1e-6 * longest_bond + 1e-12 * (bhi - blo).norm();  // rounding only
    const Vec3 lo = (tlo - Vec3::Constant(pad)).cwiseMax(blo - Vec3::Constant(query_pad)).eval();
    const Vec3 hi = (thi + Vec3::Constant(pad)).cwiseMin(bhi + Vec3::Constant(query_pad)).eval();
    if (finite_bonds > 0 && (lo.array() <= hi.array()).all())
      grid.emplace(tris, lo, hi, length_sum / static_cast<double>(finite_bonds), pad, query_pad, threads);
  }
  const bool searchable = !tris.empty() && nb > 0 && (grid.has_value() || !options.use_spatial_index);
  auto find = [&](std::ptrdiff_t e, auto&& pred) -> std::int32_t {
    const Vec3& a = x0[bi[e]];
    const Vec3& b = x0[bj[e]];
    if (!a.allFinite() || !b.allFinite()) return kNone;
    if (grid) return grid->first_cut(a, b, pred);
    for (std::size_t id = 0; id < tris.size(); ++id)
      if (pred(static_cast<std::int32_t>(id))) return static_cast<std::int32_t>(id);
    return kNone;
  };
  auto cuts = [&](std::ptrdiff_t e, std::int32_t id) {
    return classify(x0[bi[e]], x0[bj[e]], tris[static_cast<std::size_t>(id)], zt, at) == CutTest::kCut;
  };
  if (searchable) {
#pragma omp parallel for schedule(dynamic, 1024) num_threads(threads)
    for (std::ptrdiff_t e = 0; e < nbi; ++e) first[e] = find(e, [&](std::int32_t id) { return cuts(e, id); });
    keep_bonds_around_edges(x0, bi, bj, tris, owner, threads, first, find, cuts, res);
  }

  // n^TC first (serial, hence deterministic), then A^D per triangle and the oriented normals.
  std::vector<std::int32_t> ntc(tris.size(), 0);
  for (std::size_t e = 0; e < nb; ++e)
    if (first[e] != kNone) ++ntc[static_cast<std::size_t>(first[e])];
  for (std::size_t id = 0; id < tris.size(); ++id) {
    const auto [j, k] = owner[id];
    res.bonds_per_triangle_count[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)] = ntc[id];
    if (ntc[id] == 0) ++res.joints[static_cast<std::size_t>(j)].triangles_without_bonds;
  }
  const std::vector<double> ad = representative_areas(tris, owner, ntc, mean_bond_length(x0, bi, bj), res);
  for (std::size_t e = 0; e < nb; ++e) {
    if (first[e] == kNone) continue;
    const auto id = static_cast<std::size_t>(first[e]);
    const Prepared& t = tris[id];
    const auto [j, k] = owner[id];
    res.joint[e] = j;
    res.triangle[e] = k;
    // Non-zero: a cut bond is neither on the plane nor parallel to it.
    const bool forward = t.n.dot(x0[bj[e]] - x0[bi[e]]) > 0;
    res.normal[e] = forward ? t.n : Vec3(-t.n);
    res.area[e] = ad[id];
    const double along = t.n.dot(x0[bj[e]] - x0[bi[e]]);
    res.crossing[e] = std::clamp(t.n.dot(t.d - x0[bi[e]]) / along, 0.0, 1.0);
    CutResult::JointReport& rep = res.joints[static_cast<std::size_t>(j)];
    ++rep.bonds_cut;
    rep.represented_area += res.area[e];
  }
  for (const CutResult::JointReport& rep : res.joints)
    if (rep.bonds_cut == 0) res.warnings.push_back(fmt::format("joint '{}' cuts no bond", rep.name));
  return res;
}

}  // namespace dlsm::joints
