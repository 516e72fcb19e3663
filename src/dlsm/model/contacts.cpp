#include "dlsm/model/contacts.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>

#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/parallel.hpp"
#include "dlsm/laws/stiffness.hpp"
#include "dlsm/model/model.hpp"

namespace dlsm {

double Contacts::max_stiffness() const {
  double k = 0;
  for (const auto& c : properties) k = std::max(k, c.kn + c.ks);
  return k;
}

namespace {

// The adjacency of every bond by its lower particle, in (lower, partner) order.
void index_bonds(Model& m) {
  auto& c = m.contacts;
  const std::size_t n = m.particles.x0.size();
  struct Ref {
    Index lo, hi;
    std::uint8_t kind;
    std::size_t e;
  };
  std::vector<Ref> refs;
  refs.reserve(m.bonds.size() + m.joint_bond_count());
  for (std::size_t e = 0; e < m.bonds.size(); ++e)
    refs.push_back({std::min(m.bonds.i[e], m.bonds.j[e]), std::max(m.bonds.i[e], m.bonds.j[e]), 0, e});
  std::uint8_t kind = 1;
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e)
      refs.push_back({std::min(g.i[e], g.j[e]), std::max(g.i[e], g.j[e]), kind, e});
    ++kind;
  });
  std::sort(refs.begin(), refs.end(), [](const Ref& a, const Ref& b) {
    return a.lo != b.lo ? a.lo < b.lo : (a.hi != b.hi ? a.hi < b.hi : a.kind < b.kind);
  });
  c.bond_begin.assign(n + 1, 0);
  for (const auto& r : refs) ++c.bond_begin[static_cast<std::size_t>(r.lo) + 1];
  std::partial_sum(c.bond_begin.begin(), c.bond_begin.end(), c.bond_begin.begin());
  c.bond_partner.resize(refs.size());
  c.bond_kind.resize(refs.size());
  c.bond_index.resize(refs.size());
  for (std::size_t k = 0; k < refs.size(); ++k) {
    c.bond_partner[k] = refs[k].hi;
    c.bond_kind[k] = refs[k].kind;
    c.bond_index[k] = refs[k].e;
  }
}

// The released flags of the continuum bonds (kind 0) and of every joint group (kind k + 1).
std::vector<const std::vector<std::uint8_t>*> released_flags(const Model& m) {
  std::vector<const std::vector<std::uint8_t>*> out{&m.bonds.released};
  for_each_group(m.joint_groups, [&](const auto& g) { out.push_back(&g.released); });
  return out;
}

// The cell of a position (cells of side h from the origin).
std::array<std::int64_t, 3> cell_of(const Vec3& x, double h) {
  return {static_cast<std::int64_t>(std::floor(x.x() / h)), static_cast<std::int64_t>(std::floor(x.y() / h)),
          static_cast<std::int64_t>(std::floor(x.z() / h))};
}

std::size_t bucket_of(const std::array<std::int64_t, 3>& c, std::size_t buckets) {
  const auto h = static_cast<std::uint64_t>(c[0]) * 73856093ULL ^
                 static_cast<std::uint64_t>(c[1]) * 19349663ULL ^
                 static_cast<std::uint64_t>(c[2]) * 83492791ULL;
  return static_cast<std::size_t>(h & (buckets - 1));  // buckets is a power of two
}

// A point's distance from a triangle's plane along its unit normal n (signed), and whether its projection
// falls inside the triangle.
bool projects_inside(const joints::Triangle& t, const Vec3& n, const Vec3& x) {
  const Vec3 q = x - n.dot(x - t.a) * n;
  const Vec3 e[3] = {t.b - t.a, t.c - t.b, t.a - t.c};
  const Vec3 v[3] = {t.a, t.b, t.c};
  for (int k = 0; k < 3; ++k)
    if (e[k].cross(q - v[k]).dot(n) < 0) return false;
  return true;
}

// The free-surface particles that lie on a joint's surface without a bond across it (a table top beyond
// the block that rests on it, the part of an incline a block has not covered yet) face that joint too: a
// particle with fewer bonds than a full neighbourhood, within half a particle size of a joint triangle's
// plane and over the triangle, takes the joint (the first in joint order), the triangle's normal towards the
// joint, its distance from it, and the mean area of the joint's bonded face particles. Every such particle
// is tested against every triangle (with a bounding-box test first); models whose count of tests exceeds
// 2e8 skip this, with a warning.
void face_particles_on_joint_surfaces(Model& m, const std::vector<std::uint8_t>& set) {
  auto& c = m.contacts;
  auto& f = c.facing;
  const auto& p = m.particles;
  const std::size_t n = p.x0.size();
  std::vector<std::uint32_t> bonds(n, 0);
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    ++bonds[static_cast<std::size_t>(m.bonds.i[e])];
    ++bonds[static_cast<std::size_t>(m.bonds.j[e])];
  }
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      ++bonds[static_cast<std::size_t>(g.i[e])];
      ++bonds[static_cast<std::size_t>(g.j[e])];
    }
  });
  const std::uint32_t full = *std::max_element(bonds.begin(), bonds.end());
  std::vector<std::size_t> surface;
  for (std::size_t i = 0; i < n; ++i)
    if (!set[i] && bonds[i] < full) surface.push_back(i);
  std::size_t triangles = 0;
  for (const auto& jt : m.joints)
    for (const auto& srf : jt.surfaces) triangles += srf.triangles.size();
  if (double(surface.size()) * double(triangles) > 2e8) {
    log::warn(
        "contacts: {} surface particles x {} joint triangles: the particles on joint surfaces without "
        "a bond across them are not found (they meet other blocks through sphere contacts)",
        surface.size(), triangles);
    return;
  }
  // The mean area of each joint's bonded face particles.
  std::vector<double> area_sum(m.joints.size(), 0.0), count(m.joints.size(), 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (set[i]) {
      area_sum[c.joint[i] - 1] += f.area[i];
      count[c.joint[i] - 1] += 1;
    }
  const double reach = 0.5 * m.lattice.d, tiny = 1e-9 * m.lattice.d;
#pragma omp parallel for schedule(static) if (surface.size() * triangles > kParallelMin)
  for (std::size_t s = 0; s < surface.size(); ++s) {
    const std::size_t i = surface[s];
    const Vec3& x = p.x0[i];
    for (std::size_t k = 0; k < m.joints.size() && c.joint[i] == 0; ++k) {
      if (count[k] == 0) continue;
      for (const auto& srf : m.joints[k].surfaces) {
        for (const auto& t : srf.triangles) {
          const Vec3 lo = t.a.cwiseMin(t.b).cwiseMin(t.c).array() - reach;
          const Vec3 hi = t.a.cwiseMax(t.b).cwiseMax(t.c).array() + reach;
          if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any()) continue;
          const Vec3 cr = (t.b - t.a).cross(t.c - t.a);
          if (cr.squaredNorm() == 0) continue;
          const Vec3 nt = cr.normalized();
          const double h = nt.dot(t.a - x);  // > 0: the plane is on the side of +nt
          if (std::abs(h) > reach || std::abs(h) < tiny || !projects_inside(t, nt, x)) continue;
          c.joint[i] = static_cast<std::uint16_t>(k + 1);
          f.normal[i] = h > 0 ? nt : Vec3(-nt);
          f.gap[i] = std::abs(h);
          f.area[i] = area_sum[k] / count[k];
          break;
        }
        if (c.joint[i] != 0) break;
      }
    }
  }
}

// Every particle that ends a joint bond faces that joint (its first bond's, in group order): its normal
// across the joint and its distance from it, from where the bond crosses the joint.
void set_up_facing(Model& m) {
  auto& f = m.contacts.facing;
  const auto& p = m.particles;
  const std::size_t n = p.x0.size();
  if (m.joint_bond_count() == 0) {
    f = FacingContacts{};
    return;
  }
  f.normal.assign(n, Vec3::Zero());
  f.gap.assign(n, 0.0);
  f.area.assign(n, 0.0);
  f.active_bonds.assign(n, 0);
  f.state.assign(n, ContactState{});
  f.partner.assign(n, -1);
  std::vector<std::uint8_t> set(n, 0);
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      const auto i = static_cast<std::size_t>(g.i[e]);
      const auto j = static_cast<std::size_t>(g.j[e]);
      const double h = g.normal[e].dot(p.x0[j] - p.x0[i]);
      f.area[i] += 0.5 * g.area[e];
      f.area[j] += 0.5 * g.area[e];
      if (!set[i]) {
        f.normal[i] = g.normal[e];
        f.gap[i] = g.crossing[e] * h;
        set[i] = 1;
      }
      if (!set[j]) {
        f.normal[j] = -g.normal[e];
        f.gap[j] = (1.0 - g.crossing[e]) * h;
        set[j] = 1;
      }
    }
  });
  face_particles_on_joint_surfaces(m, set);
  // Partners up to 0.75 d aside at a normal spacing of one particle size must be in the list.
  m.contacts.facing_reach = 1.25 * m.lattice.d;
}

// A pair of particles that face the same joint from its two sides.
bool facing_pair(const Contacts& c, std::size_t a, std::size_t b) {
  return c.facing.any() && c.joint[a] != 0 && c.joint[a] == c.joint[b] &&
         c.facing.normal[a].dot(c.facing.normal[b]) < 0;
}

// The joint bonds of every particle that are not released, and the facing pairs of every particle (CSR).
void index_facing(Model& m) {
  auto& c = m.contacts;
  auto& f = c.facing;
  const std::size_t n = m.particles.x0.size();
  std::fill(f.active_bonds.begin(), f.active_bonds.end(), std::uint16_t{0});
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      if (!g.released.empty() && g.released[e]) continue;
      ++f.active_bonds[static_cast<std::size_t>(g.i[e])];
      ++f.active_bonds[static_cast<std::size_t>(g.j[e])];
    }
  });
  f.begin.assign(n + 1, 0);
  for (std::size_t k = 0; k < c.list.size(); ++k)
    if (c.list.facing[k]) {
      ++f.begin[static_cast<std::size_t>(c.list.i[k]) + 1];
      ++f.begin[static_cast<std::size_t>(c.list.j[k]) + 1];
    }
  std::partial_sum(f.begin.begin(), f.begin.end(), f.begin.begin());
  f.pairs.resize(f.begin[n]);
  std::vector<std::size_t> fill(f.begin.begin(), f.begin.end() - 1);
  for (std::size_t k = 0; k < c.list.size(); ++k)
    if (c.list.facing[k]) {
      f.pairs[fill[static_cast<std::size_t>(c.list.i[k])]++] = k;
      f.pairs[fill[static_cast<std::size_t>(c.list.j[k])]++] = k;
    }
}

}  // namespace

void enable_contacts(Model& m, const ContactParams& params) {
  auto& c = m.contacts;
  auto& p = m.particles;
  const double d = m.lattice.d;
  c.enabled = true;
  c.particle_size = d;
  c.distance = params.distance * d;
  c.skin = params.skin * d;
  const double release = params.release_distance * d;
  m.bonds.released.assign(m.bonds.size(), 0);
  m.bonds.release_distance = release;
  for_each_group(m.joint_groups, [&](auto& g) {
    g.released.assign(g.size(), 0);
    g.release_distance = release;
  });
  // Properties: the [contact] values per material pair, then one per joint.
  c.n_materials = m.materials.size();
  c.properties.clear();
  const double tan_phi = std::tan(params.friction_deg * std::acos(-1.0) / 180.0);
  for (std::size_t a = 0; a < c.n_materials; ++a)
    for (std::size_t b = 0; b < c.n_materials; ++b) {
      const auto& ma = m.materials[a];
      const auto& mb = m.materials[b];
      const double kn_rock = std::min(spring_stiffness(ma.E, ma.nu, m.constants.alpha).kn,
                                      spring_stiffness(mb.E, mb.nu, m.constants.alpha).kn);
      const double kn = params.normal_stiffness > 0 ? params.normal_stiffness : kn_rock;
      const double ks = params.shear_stiffness > 0 ? params.shear_stiffness : 0.5 * kn;
      c.properties.push_back({kn, ks, tan_phi});
    }
  const double face_area = std::pow(m.constants.volume, 2.0 / 3.0);
  c.face_area = face_area;
  std::vector<std::size_t> rank(JointLaws::size, 0);  // a joint's law value: the k-th joint of its law
  for (const auto& jt : m.joints)
    with_group(m.joint_groups, jt.law(),
               [&](const auto& g) { c.properties.push_back(g.laws[rank[jt.law()]++].contact(face_area)); });
  if (c.properties.size() > 0xFFFF)
    throw InputError(
        fmt::format("[contact]: {} materials and {} joints give {} contact property sets; at most "
                    "65535 are supported",
                    c.n_materials, m.joints.size(), c.properties.size()));
  const std::size_t n = p.x0.size();
  c.material.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    c.material[i] = static_cast<std::uint16_t>(m.bodies[p.body[i]].material);
  c.joint.assign(n, 0);
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e)
      for (Index k : {g.i[e], g.j[e]}) {
        auto& jt = c.joint[static_cast<std::size_t>(k)];
        if (jt == 0) jt = static_cast<std::uint16_t>(g.joint[e] + 1);
      }
  });
  index_bonds(m);
  set_up_facing(m);
  c.list.clear();
  c.rebuild_needed = true;
}

bool contacts_need_rebuild(const Model& m) {
  const auto& c = m.contacts;
  if (c.rebuild_needed || c.x_build.size() != m.particles.x0.size()) return true;
  const auto& p = m.particles;
  const double limit = 0.25 * c.skin * c.skin;
  const double moved = parallel_max(
      p.x0.size(), [&](std::size_t i) { return (p.x0[i] + p.u[i] - c.x_build[i]).squaredNorm(); });
  return moved > limit;
}

void rebuild_contacts(Model& m) {
  const auto t0 = std::chrono::steady_clock::now();
  auto& c = m.contacts;
  const auto& p = m.particles;
  const std::size_t n = p.x0.size();
  const double reach = std::max(c.distance, c.facing.any() ? c.facing_reach : 0.0) + c.skin;
  c.x_build.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.x_build[i] = p.x0[i] + p.u[i];
  // A hashed cell grid: cells of side `reach`, buckets a power of two >= 2n; the particles counting-sorted
  // by bucket, in index order within one.
  std::size_t buckets = 1;
  while (buckets < 2 * n) buckets <<= 1;
  std::vector<std::array<std::int64_t, 3>> cell(n);
  std::vector<std::size_t> start(buckets + 1, 0), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = cell_of(c.x_build[i], reach);
    ++start[bucket_of(cell[i], buckets) + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[bucket_of(cell[i], buckets)]++] = i;
  }
  const auto released = released_flags(m);
  auto bonded = [&](std::size_t i, std::size_t j) {  // i < j joined by an active (not released) bond
    for (std::size_t k = c.bond_begin[i]; k < c.bond_begin[i + 1]; ++k)
      if (static_cast<std::size_t>(c.bond_partner[k]) == j) {
        const auto& rel = *released[c.bond_kind[k]];
        if (rel.empty() || !rel[c.bond_index[k]]) return true;
      }
    return false;
  };
  // Each thread finds the pairs (i, j > i) of a contiguous run of i, in i order: concatenated in thread
  // order they are in i order for any thread count; each i's partners are then sorted.
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
  std::vector<std::vector<std::pair<Index, Index>>> found(static_cast<std::size_t>(threads));
  const double reach2 = reach * reach;
#pragma omp parallel num_threads(threads)
  {
    auto& mine = found[static_cast<std::size_t>(omp_get_thread_num())];
    std::vector<Index> partners;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      partners.clear();
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dz = -1; dz <= 1; ++dz) {
            const std::array<std::int64_t, 3> nc{cell[i][0] + dx, cell[i][1] + dy, cell[i][2] + dz};
            const std::size_t bk = bucket_of(nc, buckets);
            for (std::size_t s = start[bk]; s < start[bk + 1]; ++s) {
              const std::size_t j = order[s];
              if (j <= i || cell[j] != nc) continue;  // each pair once; other cells sharing the bucket
              if ((c.x_build[j] - c.x_build[i]).squaredNorm() >= reach2 || bonded(i, j)) continue;
              partners.push_back(static_cast<Index>(j));
            }
          }
      std::sort(partners.begin(), partners.end());
      for (Index j : partners) mine.emplace_back(static_cast<Index>(i), j);
    }
  }
  // The new list, with the history of the pairs the old one held (both sorted: one merge).
  ContactList next;
  const ContactList& old = c.list;
  std::size_t o = 0;
  for (const auto& run : found)
    for (const auto& [i, j] : run) {
      while (o < old.size() && (old.i[o] < i || (old.i[o] == i && old.j[o] < j))) ++o;
      const bool kept = o < old.size() && old.i[o] == i && old.j[o] == j;
      const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
      const std::uint16_t ja = c.joint[a], jb = c.joint[b];
      const std::uint16_t prop =
          ja != 0 && ja == jb ? static_cast<std::uint16_t>(c.n_materials * c.n_materials + ja - 1)
                              : static_cast<std::uint16_t>(c.material[a] * c.n_materials + c.material[b]);
      next.i.push_back(i);
      next.j.push_back(j);
      next.property.push_back(prop);
      next.facing.push_back(facing_pair(c, a, b) ? 1 : 0);
      next.state.push_back(kept ? old.state[o] : ContactState{});
    }
  c.list = std::move(next);
  if (c.facing.any()) index_facing(m);
  c.rebuild_needed = false;
  ++c.builds;
  c.build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace dlsm
