#include "dlsm/solver/solver.hpp"

#include <chrono>
#include <cmath>
#include <numbers>

#include "dlsm/core/error.hpp"
#include "dlsm/core/parallel.hpp"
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

Solver::Solver(Model& model, double dt, Kinematics kinematics)
    : model_(model), dt_(dt), kinematics_(kinematics) {
  if (model_.contacts.enabled && kinematics != Kinematics::kLarge)
    throw InputError("[contact]: new contacts need solver.kinematics = \"large\"");
  set_large_kinematics(model_.particles, kinematics == Kinematics::kLarge, model_.joint_bond_count() > 0);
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
  const IntegrationStep integration{dt_, cond_.damping.local, cond_.damping.viscous, g, n};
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
  with_continuum_laws(model_, [&](const auto& laws) {
    compute_strain_and_forces(p, b, laws, newly_broken_, magnitude, fused ? &integration : nullptr);
  });
  last_broken_.clear();
  for (std::size_t e : newly_broken_) {
    remove_from_moment(p, b, e);
    last_broken_.push_back({clock_.steps, clock_.time, kContinuumGroup, e, b.state[e] == kBrokenTension});
  }
  int group = 0;
  std::size_t joint_broken = 0;
  for_each_group(model_.joint_groups, [&](auto& jg) {
    joint_events_.clear();
    add_joint_forces(p, jg, joint_events_, magnitude);
    for (const auto& ev : joint_events_)
      last_broken_.push_back({clock_.steps, clock_.time, group, ev.bond, ev.event == kJointBrokeTension});
    joint_broken += joint_events_.size();
    ++group;
  });
  clock_.broken_continuum += newly_broken_.size();
  clock_.broken_joint += joint_broken;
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
  clock_.time += dt_;
  clock_.stage_time += dt_;
  ++clock_.steps;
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
  auto& p = model_.particles;
  compute_strain(p, model_.bonds);
  auto acc =
      with_continuum_laws(model_, [&](const auto& laws) { return continuum_virial(p, model_.bonds, laws); });
  for_each_group(model_.joint_groups, [&](const auto& g) { add_joint_virial(p, g, acc); });
  return virial_to_stress(p, acc);
}

Metrics Solver::metrics() {
  auto& p = model_.particles;
  compute_strain(p, model_.bonds);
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
