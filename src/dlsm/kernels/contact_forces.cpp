#include "dlsm/kernels/contact_forces.hpp"

#include <algorithm>

#include "dlsm/core/parallel.hpp"

namespace dlsm {

namespace {

// The current vector i -> j of listed pair k.
Vec3 pair_vector(const Particles& p, const ContactList& l, std::size_t k) {
  const auto i = static_cast<std::size_t>(l.i[k]);
  const auto j = static_cast<std::size_t>(l.j[k]);
  return (p.x0[j] + p.u[j]) - (p.x0[i] + p.u[i]);
}

ContactKinematics contact_kinematics(const Particles& p, const Contacts& c, std::size_t k, double dt) {
  const Vec3 d = pair_vector(p, c.list, k);
  const double r = d.norm();
  const auto i = static_cast<std::size_t>(c.list.i[k]);
  const auto j = static_cast<std::size_t>(c.list.j[k]);
  // Coincident centres have no direction: the overlap is then the whole distance, along x (never reached
  // in practice, the contact pushes the particles apart long before).
  const Vec3 n = r > 0 ? Vec3(d / r) : Vec3(Vec3::UnitX());
  return {n, c.distance - r, Vec3((p.v[j] - p.v[i]) * dt)};
}

}  // namespace

ContactCounts add_contact_forces(Particles& p, Contacts& c, double dt, std::vector<double>* magnitude) {
  auto& l = c.list;
  const std::size_t n = l.size();
  std::vector<Vec3> force(n);
  std::vector<double> overlap(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t k = 0; k < n; ++k) {
    const ContactKinematics ck = contact_kinematics(p, c, k, dt);
    const ContactResponse r = LinearCoulombContact::respond(c.properties[l.property[k]], ck, l.state[k]);
    l.state[k] = r.state;
    force[k] = r.force;
    overlap[k] = ck.overlap;
  }
  ContactCounts counts;
  for (std::size_t k = 0; k < n; ++k) {
    if (!l.state[k].touching()) continue;
    const auto i = static_cast<std::size_t>(l.i[k]);
    const auto j = static_cast<std::size_t>(l.j[k]);
    p.f[i] += force[k];
    p.f[j] -= force[k];
    if (magnitude) {
      const double m = force[k].norm();
      (*magnitude)[i] += m;
      (*magnitude)[j] += m;
    }
    ++counts.touching;
    counts.sliding += l.state[k].sliding() ? 1 : 0;
    counts.max_overlap = std::max(counts.max_overlap, overlap[k]);
  }
  c.max_overlap = std::max(c.max_overlap, counts.max_overlap);
  return counts;
}

ContactCounts count_contacts(const Particles& p, const Contacts& c) {
  ContactCounts counts;
  for (std::size_t k = 0; k < c.list.size(); ++k) {
    if (!c.list.state[k].touching()) continue;
    ++counts.touching;
    counts.sliding += c.list.state[k].sliding() ? 1 : 0;
    counts.max_overlap = std::max(counts.max_overlap, c.distance - pair_vector(p, c.list, k).norm());
  }
  return counts;
}

double contact_energy(const Particles& p, const Contacts& c) {
  return deterministic_sum(c.list.size(), [&](std::size_t k) {
    return LinearCoulombContact::energy(c.properties[c.list.property[k]],
                                        c.distance - pair_vector(p, c.list, k).norm(), c.list.state[k]);
  });
}

Vec3 contact_force(const Particles& p, const Contacts& c, std::size_t k) {
  const auto& s = c.list.state[k];
  if (!s.touching()) return Vec3::Zero();
  const Vec3 d = pair_vector(p, c.list, k);
  const double r = d.norm();
  const Vec3 n = r > 0 ? Vec3(d / r) : Vec3(Vec3::UnitX());
  return -c.properties[c.list.property[k]].kn * std::max(0.0, c.distance - r) * n + s.shear;
}

}  // namespace dlsm
