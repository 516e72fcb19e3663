#include "dlsm/solver/domain.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "dlsm/core/error.hpp"

namespace dlsm {

namespace {

std::size_t lower_particle(Index i, Index j) {
  return static_cast<std::size_t>(std::min(i, j));
}

// The slabs [lo, hi) of a bond set of slab width w that hold every bond touching a particle of `owned`.
SlabRange touching(const BondSlabs& sl, const ParticleRange& owned) {
  if (owned.size() == 0) return {owned.first, owned.first};
  const std::size_t w = sl.width;
  const std::size_t lo = owned.first / w, hi = (owned.last - 1) / w + 1;
  return {lo > 0 ? lo - 1 : 0, std::min(sl.count(), hi)};
}

// The particles the bonds of slabs r touch.
ParticleRange particles_of(const BondSlabs& sl, SlabRange r, std::size_t n) {
  if (r.hi <= r.lo) return {};
  return {std::min(n, r.lo * sl.width), std::min(n, (r.hi + 1) * sl.width)};
}

void widen(ParticleRange& a, const ParticleRange& b) {
  if (b.size() == 0) return;
  if (a.size() == 0) {
    a = b;
    return;
  }
  a.first = std::min(a.first, b.first);
  a.last = std::max(a.last, b.last);
}

}  // namespace

Domain decompose(const Model& m, int rank, int size) {
  if (m.particles.large_kinematics())
    throw InputError(fmt::format(
        "solver.kinematics = \"large\" on {} MPI ranks: large kinematics runs on one rank only (its block "
        "rotations are a pass over the whole model); run it without mpirun",
        size));
  if (m.contacts.enabled)
    throw InputError(
        fmt::format("[contact] on {} MPI ranks: new contacts run on one rank only (particles do not migrate "
                    "between ranks yet); run the case without mpirun",
                    size));
  Domain d;
  d.rank = rank;
  d.size = size;
  const std::size_t n = m.particles.x0.size();
  const BondSlabs& sl = m.bonds.slabs;
  const std::size_t nslabs = sl.count(), pairs = (nslabs + 1) / 2;
  // Work per slab pair: its continuum bonds and the joint bonds whose lower particle lies in it.
  std::vector<double> work(pairs, 0.0);
  for (std::size_t s = 0; s < nslabs; ++s) work[s / 2] += double(sl.begin[s + 1] - sl.begin[s]);
  for_each_group(m.joint_groups, [&](const auto& g) {
    std::size_t prev = 0;
    for (std::size_t e = 0; e < g.size(); ++e) {
      const std::size_t lo = lower_particle(g.i[e], g.j[e]);
      // owned_bonds() relies on this order (slab_partition keeps generated bonds in it).
      if (lo < prev)
        throw RuntimeError(
            "the joint bonds are not stored in order of their lower particle: this model cannot be "
            "distributed over ranks (run it on one rank)");
      prev = lo;
      work[std::min(pairs - 1, lo / (2 * sl.width))] += 1.0;
    }
  });
  double total = 0;
  for (double w : work) total += w;
  // Cut k at the first pair whose cumulative work reaches k / size of the total.
  std::vector<std::size_t> cut(static_cast<std::size_t>(size) + 1, pairs);
  cut[0] = 0;
  {
    double acc = 0;
    std::size_t k = 1;
    for (std::size_t q = 0; q < pairs && k < cut.size() - 1; ++q) {
      acc += work[q];
      while (k < cut.size() - 1 && acc >= total * double(k) / double(size)) cut[k++] = q + 1;
    }
  }
  for (int r = 0; r < size; ++r) {
    RankShare s;
    s.slab_first = std::min(nslabs, 2 * cut[static_cast<std::size_t>(r)]);
    s.slab_last = std::min(nslabs, 2 * cut[static_cast<std::size_t>(r) + 1]);
    s.owned = {std::min(n, s.slab_first * sl.width), r + 1 == size ? n : std::min(n, s.slab_last * sl.width)};
    if (s.slab_first < s.slab_last) {
      // Strain of every particle the force pass's bonds join: their slabs and the slab below.
      s.window.force = {s.slab_first > 0 ? s.slab_first - 1 : 0, s.slab_last};
      s.window.strain = {s.slab_first >= 2 ? s.slab_first - 2 : 0, std::min(nslabs, s.slab_last + 1)};
    } else {
      s.window.force = s.window.strain = {0, 0};  // nothing to visit
    }
    widen(s.read, particles_of(sl, s.window.strain, n));
    for_each_group(m.joint_groups, [&](const auto& g) {
      const SlabRange jr = touching(g.slabs, s.owned);
      s.joint.push_back(jr);
      widen(s.read, particles_of(g.slabs, jr, n));
    });
    widen(s.read, s.owned);
    d.owned_first.push_back(s.owned.first);
    d.owned_count.push_back(s.owned.size());
    OwnedRows& rows = d.rows.emplace_back();
    rows.particles = s.owned;
    rows.bonds = {sl.begin[s.slab_first], sl.begin[s.slab_last]};
    for_each_group(m.joint_groups, [&](const auto& g) { rows.joint.push_back(owned_bonds(g, s.owned)); });
    d.shares.push_back(std::move(s));
  }
  return d;
}

ParticleRange ghosts_from(const Domain& d, int from, int to) {
  if (from == to) return {};
  const ParticleRange& own = d.shares[static_cast<std::size_t>(from)].owned;
  const RankShare& dst = d.shares[static_cast<std::size_t>(to)];
  const ParticleRange r{std::max(own.first, dst.read.first), std::min(own.last, dst.read.last)};
  return r.size() > 0 ? r : ParticleRange{};
}

}  // namespace dlsm
