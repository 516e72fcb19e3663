#include "dlsm/solver/solver.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <type_traits>

#include "dlsm/core/error.hpp"
#include "dlsm/core/parallel.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/kernels/contact_forces.hpp"
#include "dlsm/kernels/continuum_forces.hpp"
#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/kernels/joint_forces.hpp"
#include "dlsm/kernels/large.hpp"
#include "dlsm/kernels/measures.hpp"
#include "dlsm/kernels/strain.hpp"
#include "dlsm/model/moments.hpp"

namespace dlsm {

double stable_time_step(const Model& m, double safety) {
  const auto& p = m.particles;
  const auto& b = m.bonds;
  std::vector<double> ksum(p.x0.size(), 0.0);
  with_continuum_laws(m, [&](const auto& laws) {
    for (std::size_t e = 0; e < b.size(); ++e) {
      const double k = laws[b.law[e]].stiffness();
      ksum[static_cast<std::size_t>(b.i[e])] += k;
      ksum[static_cast<std::size_t>(b.j[e])] += k;
    }
  });
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      const double k = g.laws[g.law[e]].stiffness() * g.area[e];
      ksum[static_cast<std::size_t>(g.i[e])] += k;
      ksum[static_cast<std::size_t>(g.j[e])] += k;
    }
  });
  if (m.contacts.enabled) {
    // A particle can touch at most as many particles as it lost bonds (the lattice's coordination is at
    // least the 12 equal spheres that can touch one): each free bond slot may hold a contact.
    std::vector<std::uint32_t> bonds_of(ksum.size(), 0);
    for (std::size_t e = 0; e < b.size(); ++e) {
      ++bonds_of[static_cast<std::size_t>(b.i[e])];
      ++bonds_of[static_cast<std::size_t>(b.j[e])];
    }
    for_each_group(m.joint_groups, [&](const auto& g) {
      for (std::size_t e = 0; e < g.size(); ++e) {
        ++bonds_of[static_cast<std::size_t>(g.i[e])];
        ++bonds_of[static_cast<std::size_t>(g.j[e])];
      }
    });
    const std::uint32_t full = std::max<std::uint32_t>(
        12, bonds_of.empty() ? 0 : *std::max_element(bonds_of.begin(), bonds_of.end()));
    const double kc = m.contacts.max_stiffness();
    for (std::size_t i = 0; i < ksum.size(); ++i) ksum[i] += double(full - std::min(full, bonds_of[i])) * kc;
  }
  double dt = kInf;
  for (std::size_t i = 0; i < ksum.size(); ++i)
    if (ksum[i] > 0) dt = std::min(dt, std::sqrt(2.0 * p.mass[i] / ksum[i]));
  return safety * dt;
}

Solver::Solver(Model& model, double dt, Kinematics kinematics, JointRotation joint_rotation)
    : model_(model), dt_(dt), kinematics_(kinematics) {
  if (model_.contacts.enabled && kinematics != Kinematics::kLarge)
    throw InputError("[contact]: new contacts need solver.kinematics = \"large\"");
  set_large_kinematics(model_.particles, kinematics == Kinematics::kLarge, model_.joint_bond_count() > 0);
  auto& p = model_.particles;
  if (kinematics == Kinematics::kSmall && joint_rotation == JointRotation::kRemoved &&
      model_.joint_bond_count() > 0) {
    model_.rotation_stencil = rotation_stencil(p.size(), model_.bonds, model_.joint_groups);
    p.joint_rotation.assign(p.x0.size(), Vec3::Zero());
    p.joint_couple.assign(p.x0.size(), Vec3::Zero());
  } else {
    model_.rotation_stencil = {};
    p.joint_rotation = {};
    p.joint_couple = {};
  }
}

void Solver::set_conditions(Conditions c) {
  cond_ = std::move(c);
  clock_.stage_time = 0;
  auto& p = model_.particles;
  std::fill(p.fixed.begin(), p.fixed.end(), std::uint8_t{0});
  for (const auto& vc : cond_.constraints)
    for (Index i : vc.particles) p.fixed[static_cast<std::size_t>(i)] |= vc.mask;
}

void Solver::step(bool measure) {
  auto& p = model_.particles;
  auto& b = model_.bonds;
  std::vector<double>* magnitude = measure ? &magnitude_ : nullptr;
  const Vec3 g = cond_.gravity * cond_.gravity_scale(clock_.stage_time);
  const std::size_t n = static_cast<std::size_t>(p.n_owned);
  // A distributed step (solver/domain.hpp) integrates this rank's particles and evaluates the bonds that
  // touch them; the rest of the arrays are read as ghosts or not at all.
  const bool dist = domain_.distributed();
  const RankShare* share = dist ? &domain_.mine() : nullptr;
  const IntegrationStep integration{dt_, cond_.damping.local,          cond_.damping.viscous,
                                    g,   dist ? share->owned.last : n, dist ? share->owned.first : 0};
  // Prescribed velocities at t + dt/2 (the bond passes do not read v).
  auto prescribe_velocities = [&] {
    for (const auto& vc : cond_.constraints) {
      const Vec3 vel = vc.velocity * vc.scale(clock_.stage_time + 0.5 * dt_);
      for (Index i : vc.particles)
        for (int c = 0; c < 3; ++c)
          if (vc.mask & (1u << c)) p.v[static_cast<std::size_t>(i)][c] = vel[c];
    }
  };
  // When the continuum bonds give every force (no joint bonds, no loads) and no ratio is measured, the
  // integration runs inside the bond sweep, on each slab once its forces are final (bitwise the same).
  const bool fused =
      !measure && cond_.loads.empty() && model_.joint_bond_count() == 0 && !model_.contacts.enabled;
  if (fused) prescribe_velocities();
  newly_broken_.clear();
  // The joint bonds' particles' rotations at this step's u, from the clusters the strain pass uses (a
  // distributed step: those it reads; the joint bonds of its window join owned particles and ghosts whose
  // clusters it holds).
  const Index read_first = dist ? static_cast<Index>(share->read.first) : 0;
  const Index read_last = dist ? static_cast<Index>(share->read.last) : p.size();
  compute_joint_rotations(p, b, model_.rotation_stencil, read_first, read_last);
  with_continuum_laws(model_, [&](const auto& laws) {
    compute_strain_and_forces(p, b, laws, newly_broken_, magnitude, fused ? &integration : nullptr,
                              dist ? share->window : SlabWindow{});
  });
  last_broken_.clear();
  if (!dist) {
    for (std::size_t e : newly_broken_) {
      last_broken_.push_back({clock_.steps, clock_.time, kContinuumGroup, e, b.state[e] == kBrokenTension});
    }
    clock_.broken_continuum += newly_broken_.size();
  } else {
    // The moments change after the boundary exchange, with the neighbours' breaks, in bond order. This
    // rank reports the bonds of its own slabs.
    const std::size_t lo = b.slabs.begin[share->slab_first], hi = b.slabs.begin[share->slab_last];
    for (std::size_t e : newly_broken_)
      if (e >= lo && e < hi) {
        own_events_.push_back({clock_.steps, clock_.time, kContinuumGroup, e, b.state[e] == kBrokenTension});
        ++own_broken_continuum_;
      }
  }
  clear_joint_couples(p, model_.rotation_stencil);
  int group = 0;
  for_each_group(model_.joint_groups, [&](auto& jg) {
    joint_events_.clear();
    add_joint_forces(p, jg, joint_events_, magnitude,
                     dist ? share->joint[static_cast<std::size_t>(group)] : SlabRange{});
    for (const auto& ev : joint_events_) {
      const BrokenBond broken{clock_.steps, clock_.time, group, ev.bond, ev.event == kJointBrokeTension};
      if (!dist) {
        last_broken_.push_back(broken);
        ++clock_.broken_joint;
      } else if (share->owned.contains(static_cast<std::size_t>(std::min(jg.i[ev.bond], jg.j[ev.bond])))) {
        own_events_.push_back(broken);
        ++own_broken_joint_;
      }
    }
    ++group;
  });
  if (!model_.rotation_stencil.empty()) {
    // The joint bonds' forces on the clusters of the rotations they take out. A ghost's couple is complete
    // only on its owner (which evaluates all of its joint bonds): it comes from there.
    if (dist) exchange_joint_couples();
    add_rotation_reactions(p, b, model_.rotation_stencil, read_first, read_last, magnitude);
  }
  if (model_.contacts.enabled) add_contacts(magnitude);

  if (!fused) {
    // External loads at time t.
    for (const auto& set : cond_.loads) {
      const double s = set.scale(clock_.stage_time);
      for (std::size_t k = 0; k < set.particles.size(); ++k)
        p.f[static_cast<std::size_t>(set.particles[k])] += s * set.force[k];
    }
    prescribe_velocities();
    if (measure) {
      if (dist) {  // the ratio is a sum over every particle, in the serial order
        const auto t0 = std::chrono::steady_clock::now();
        gather_owned(p.f.data(), sizeof(Vec3));
        gather_owned(magnitude_.data(), sizeof(double));
        sync_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      }
      const double ratio_num = deterministic_sum(n, [&](std::size_t i) {
        Vec3 F = p.f[i] + p.mass[i] * g;
        for (int c = 0; c < 3; ++c)
          if (p.fixed[i] & (1u << c)) F[c] = 0;
        return F.norm();
      });
      double ratio_den =
          deterministic_sum(n, [&](std::size_t i) { return magnitude_[i] + p.mass[i] * g.norm(); });
      for (const auto& set : cond_.loads)
        for (const auto& fl : set.force) ratio_den += fl.norm() * set.scale(clock_.stage_time);
      clock_.last_ratio = ratio_den > 0 ? ratio_num / ratio_den : 0.0;
    }
    // The central-difference update with damping (kernels/integrate-inl.hpp), on the active kernel.
    kernels().integrate(p, integration);
  }
  if (dist) {
    exchange_boundary();
    synced_motion_ = synced_whole_ = false;
  } else {
    // The clusters change at the end of the step, as in a distributed one (exchange_boundary): the joint
    // rotations' reactions use the clusters their rotations were computed from.
    for (std::size_t e : newly_broken_) remove_from_moment(p, b, e);
  }
  clock_.time += dt_;
  clock_.stage_time += dt_;
  ++clock_.steps;
}

void Solver::distribute(ranks::Group group) {
  if (ranks::size(group) <= 1) return;
  group_ = group;
  domain_ = decompose(model_, ranks::rank(group), ranks::size(group));
  synced_clock_ = clock_;
  own_broken_continuum_ = own_broken_joint_ = 0;
}

namespace {

template <class T>
void append_bytes(std::vector<char>& buf, const T* data, std::size_t count) {
  const auto* c = reinterpret_cast<const char*>(data);
  buf.insert(buf.end(), c, c + count * sizeof(T));
}

template <class T>
const char* read_bytes(const char* at, const char* end, T* data, std::size_t count) {
  DLSM_CHECK(at + count * sizeof(T) <= end, "boundary message shorter than its content");
  std::memcpy(static_cast<void*>(data), at, count * sizeof(T));
  return at + count * sizeof(T);
}

}  // namespace

template <class Make, class Read>
void Solver::halo_exchange(Make&& make, Read&& read) {
  std::vector<ranks::Outgoing> sends;
  std::vector<int> from;
  std::vector<ParticleRange> from_range;
  for (int q = 0; q < domain_.size; ++q) {
    if (q == domain_.rank) continue;
    const ParticleRange out = ghosts_from(domain_, domain_.rank, q);
    if (out.size() > 0) {
      ranks::Outgoing msg{q, make(q, out)};
      bytes_sent_ += msg.data.size();
      sends.push_back(std::move(msg));
    }
    const ParticleRange in = ghosts_from(domain_, q, domain_.rank);
    if (in.size() > 0) {
      from.push_back(q);
      from_range.push_back(in);
    }
  }
  const auto got = ranks::exchange(sends, from, group_);
  for (std::size_t k = 0; k < got.size(); ++k) read(from_range[k], got[k]);
}

// To each neighbour: the displacements of its ghosts that this rank owns, and the continuum bonds of this
// rank's slabs that broke this step and that its strain pass reads but its force pass does not evaluate.
// From each: the same. Then the moment matrices of every bond broken in this rank's window change, in bond
// order (the serial order).
void Solver::exchange_boundary() {
  const auto t0 = std::chrono::steady_clock::now();
  auto& p = model_.particles;
  auto& b = model_.bonds;
  const RankShare& me = domain_.mine();
  const std::size_t own_lo = b.slabs.begin[me.slab_first], own_hi = b.slabs.begin[me.slab_last];
  std::vector<std::size_t> window_breaks = newly_broken_;
  halo_exchange(
      [&](int q, const ParticleRange& out) {
        const RankShare& dst = domain_.shares[static_cast<std::size_t>(q)];
        std::vector<std::uint64_t> breaks;
        for (std::size_t e : newly_broken_) {
          if (e < own_lo || e >= own_hi) continue;
          const std::size_t s = static_cast<std::size_t>(std::min(b.i[e], b.j[e])) / b.slabs.width;
          const bool read = s >= dst.window.strain.lo && s < dst.window.strain.hi;
          const bool evaluated = s >= dst.window.force.lo && s < dst.window.force.hi;
          if (read && !evaluated) breaks.push_back(e);
        }
        std::vector<char> data;
        data.reserve(out.size() * sizeof(Vec3) + (1 + 2 * breaks.size()) * sizeof(std::uint64_t));
        append_bytes(data, p.u.data() + out.first, out.size());
        const std::uint64_t nb = breaks.size();
        append_bytes(data, &nb, 1);
        append_bytes(data, breaks.data(), breaks.size());
        for (std::uint64_t e : breaks) {
          const std::uint64_t st = b.state[e];
          append_bytes(data, &st, 1);
        }
        return data;
      },
      [&](const ParticleRange& in, const std::vector<char>& msg) {
        const char* at = msg.data();
        const char* end = at + msg.size();
        at = read_bytes(at, end, p.u.data() + in.first, in.size());
        std::uint64_t nb = 0;
        at = read_bytes(at, end, &nb, 1);
        std::vector<std::uint64_t> breaks(nb), states(nb);
        at = read_bytes(at, end, breaks.data(), nb);
        at = read_bytes(at, end, states.data(), nb);
        for (std::size_t q = 0; q < nb; ++q) {
          DLSM_CHECK(breaks[q] < b.size(), "boundary message names a bond beyond the bond count");
          b.state[breaks[q]] = static_cast<std::uint8_t>(states[q]);
          window_breaks.push_back(breaks[q]);
        }
      });
  std::sort(window_breaks.begin(), window_breaks.end());
  for (std::size_t e : window_breaks) remove_from_moment(p, b, e);
  exchange_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// To each neighbour: the joint couples of the stencil particles among its ghosts that this rank owns (in
// stencil order); from each, the same, replacing this rank's partial sums for them.
void Solver::exchange_joint_couples() {
  const auto t0 = std::chrono::steady_clock::now();
  auto& p = model_.particles;
  const RotationStencil& st = model_.rotation_stencil;
  auto stencil_in = [&](const ParticleRange& r) {
    const auto lo = std::lower_bound(st.particle.begin(), st.particle.end(), static_cast<Index>(r.first));
    const auto hi = std::lower_bound(st.particle.begin(), st.particle.end(), static_cast<Index>(r.last));
    return std::pair{lo, hi};
  };
  halo_exchange(
      [&](int, const ParticleRange& out) {
        std::vector<char> data;
        const auto [lo, hi] = stencil_in(out);
        for (auto it = lo; it != hi; ++it)
          append_bytes(data, &p.joint_couple[static_cast<std::size_t>(*it)], 1);
        return data;
      },
      [&](const ParticleRange& in, const std::vector<char>& msg) {
        const char* at = msg.data();
        const char* end = at + msg.size();
        const auto [lo, hi] = stencil_in(in);
        for (auto it = lo; it != hi; ++it)
          at = read_bytes(at, end, &p.joint_couple[static_cast<std::size_t>(*it)], 1);
        DLSM_CHECK(at == end, "joint couple message longer than its content");
      });
  exchange_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void Solver::gather_owned(void* data, std::size_t unit) {
  ranks::all_gather_blocks(data, unit, domain_.owned_first, domain_.owned_count, group_);
}

void Solver::synchronize(Sync what) {
  if (!domain_.distributed() || synced_whole_ || (what == Sync::kMotion && synced_motion_)) return;
  const auto t0 = std::chrono::steady_clock::now();
  auto& p = model_.particles;
  auto& b = model_.bonds;
  if (!synced_motion_) {
    for (auto* arr : {&p.u, &p.v}) gather_owned(arr->data(), sizeof(Vec3));
    // The breaks since the last call, in the serial order: step, then continuum before joint groups, then
    // bond (added to the step's list: step() clears it).
    std::string mine(own_events_.size() * sizeof(BrokenBond), '\0');
    if (!own_events_.empty()) std::memcpy(mine.data(), own_events_.data(), mine.size());
    own_events_.clear();
    const std::size_t before = last_broken_.size();
    for (const auto& text : ranks::all_gather(mine, group_)) {
      const std::size_t k = text.size() / sizeof(BrokenBond);
      const std::size_t at = last_broken_.size();
      last_broken_.resize(at + k);
      if (k) std::memcpy(static_cast<void*>(last_broken_.data() + at), text.data(), k * sizeof(BrokenBond));
    }
    std::sort(last_broken_.begin() + static_cast<std::ptrdiff_t>(before), last_broken_.end(),
              [](const BrokenBond& x, const BrokenBond& y) {
                if (x.step != y.step) return x.step < y.step;
                if (x.group != y.group) return x.group < y.group;
                return x.bond < y.bond;
              });
    clock_.broken_continuum = synced_clock_.broken_continuum + ranks::sum(own_broken_continuum_, group_);
    clock_.broken_joint = synced_clock_.broken_joint + ranks::sum(own_broken_joint_, group_);
    synced_motion_ = true;
  }
  if (what == Sync::kWhole) {
    gather_owned(p.f.data(), sizeof(Vec3));
    for (int c = 0; c < 6; ++c) {
      gather_owned(p.strain.component(c), sizeof(double));
      gather_owned(p.moment_inv.component(c), sizeof(double));
    }
    if (!p.moment_bulk.empty()) gather_owned(p.moment_bulk.data(), 1);
    // The bonds' states: each rank's own bonds (Domain::rows: those of its slabs, whose lower particle it
    // owns).
    const auto blocks = [&](auto range_of) {
      std::pair<std::vector<std::size_t>, std::vector<std::size_t>> fc;
      for (const auto& rw : domain_.rows) {
        const auto [lo, hi] = range_of(rw);
        fc.first.push_back(lo);
        fc.second.push_back(hi - lo);
      }
      return fc;
    };
    {
      const auto [first, count] = blocks([](const OwnedRows& rw) { return rw.bonds; });
      ranks::all_gather_blocks(b.state.data(), sizeof(std::uint8_t), first, count, group_);
    }
    std::size_t k = 0;
    for_each_group(model_.joint_groups, [&](auto& g) {
      using State = typename std::decay_t<decltype(g.state)>::value_type;
      // Flags, doubles and fixed-size Eigen vectors (arrays of doubles, no pointers): sent as bytes, like u.
      static_assert(std::is_standard_layout_v<State> || std::is_trivially_destructible_v<State>);
      const std::size_t group = k++;
      if (g.size() == 0) return;
      const auto [first, count] = blocks([&](const OwnedRows& rw) { return rw.joint[group]; });
      ranks::all_gather_blocks(g.state.data(), sizeof(State), first, count, group_);
    });
    synced_whole_ = true;
  }
  sync_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void Solver::add_contacts(std::vector<double>* magnitude) {
  auto& c = model_.contacts;
  // A bond released since the last build hands its pair over: the list must be built again to hold it.
  std::size_t releases = model_.bonds.releases;
  for_each_group(model_.joint_groups, [&](const auto& g) { releases += g.releases; });
  const bool on_release = releases != releases_at_build_;
  if (on_release) c.rebuild_needed = true;
  const auto t_check = std::chrono::steady_clock::now();
  const bool rebuild = contacts_need_rebuild(model_);
  c.check_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_check).count();
  if (rebuild) {
    if (on_release) ++c.builds_on_release;
    rebuild_contacts(model_);
    releases_at_build_ = releases;
  }
  const auto t0 = std::chrono::steady_clock::now();
  add_contact_forces(model_.particles, c, dt_, magnitude);
  c.force_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<Sym3> Solver::particle_stress() {
  synchronize();
  auto& p = model_.particles;
  compute_strain(p, model_.bonds);
  compute_joint_rotations(p, model_.bonds, model_.rotation_stencil, 0, p.size());
  auto acc =
      with_continuum_laws(model_, [&](const auto& laws) { return continuum_virial(p, model_.bonds, laws); });
  for_each_group(model_.joint_groups, [&](const auto& g) { add_joint_virial(p, g, acc); });
  if (!model_.rotation_stencil.empty()) {
    // The joint bonds' reactions on the clusters of their particles' rotations, from the couples at this u.
    clear_joint_couples(p, model_.rotation_stencil);
    for_each_group(model_.joint_groups, [&](const auto& g) {
      for (std::size_t e = 0; e < g.size(); ++e) add_joint_couple(p, g, e, joint_bond_force(p, g, e));
    });
    const auto& b = model_.bonds;
    for_each_rotation_reaction(p, b, model_.rotation_stencil, 0, p.size(), [&](std::size_t e, const Vec3& h) {
      const auto& g = b.directions[b.dir[e]];
      const Mat3 fx = h * (g.l * g.n).transpose();
      acc[static_cast<std::size_t>(b.i[e])] += fx;
      acc[static_cast<std::size_t>(b.j[e])] += fx;
    });
  }
  return virial_to_stress(p, acc);
}

Metrics Solver::metrics() {
  synchronize();
  auto& p = model_.particles;
  compute_strain(p, model_.bonds);
  compute_joint_rotations(p, model_.bonds, model_.rotation_stencil, 0, p.size());
  Metrics m = quick_metrics();
  m.strain_energy =
      with_continuum_laws(model_, [&](const auto& laws) { return bond_energy(p, model_.bonds, laws); });
  for_each_group(model_.joint_groups, [&](const auto& g) {
    m.strain_energy += joint_energy(p, g);
    for (const auto& st : g.state) m.sliding_joint_bonds += st.sliding() ? 1 : 0;
  });
  if (model_.contacts.enabled) m.strain_energy += contact_energy(p, model_.contacts);
  m.finite = m.finite && std::isfinite(m.strain_energy);
  return m;
}

Metrics Solver::quick_metrics() const {
  assert(synced_motion_);
  const auto& p = model_.particles;
  const std::size_t n = static_cast<std::size_t>(p.n_owned);
  Metrics m;
  m.kinetic_energy =
      deterministic_sum(n, [&](std::size_t i) { return 0.5 * p.mass[i] * p.v[i].squaredNorm(); });
  m.unbalanced_ratio = clock_.last_ratio;
  m.max_displacement = std::sqrt(parallel_max(n, [&](std::size_t i) { return p.u[i].squaredNorm(); }));
  m.max_velocity = std::sqrt(parallel_max(n, [&](std::size_t i) { return p.v[i].squaredNorm(); }));
  m.broken_bonds = static_cast<std::size_t>(clock_.broken_continuum);
  m.broken_joint_bonds = static_cast<std::size_t>(clock_.broken_joint);
  if (model_.contacts.enabled) {
    const ContactCounts c = count_contacts(p, model_.contacts);
    m.contacts = c.touching;
    m.sliding_contacts = c.sliding;
    m.max_overlap = c.max_overlap;
  }
  // max() ignores NaN, so test the displacement sum as well.
  const double usum = deterministic_sum(n, [&](std::size_t i) { return p.u[i].squaredNorm(); });
  m.finite = std::isfinite(m.kinetic_energy) && std::isfinite(usum);
  return m;
}

}  // namespace dlsm
