#include "dlsm/kernels/contact_forces.hpp"

#include <algorithm>

#include "dlsm/core/parallel.hpp"
#include "dlsm/kernels/large.hpp"

namespace dlsm {

namespace {

// The current vector i -> j of listed pair k.
Vec3 pair_vector(const Particles& p, const ContactList& l, std::size_t k) {
  const auto i = static_cast<std::size_t>(l.i[k]);
  const auto j = static_cast<std::size_t>(l.j[k]);
  return (p.x0[j] + p.u[j]) - (p.x0[i] + p.u[i]);
}

// The distance a sphere contact's overlap is measured from: its rest distance while it touches, else the
// contact distance, or the current distance if that is closer (ContactState::rest).
double rest_distance(const Contacts& c, std::size_t k, double r) {
  const auto& s = c.list.state[k];
  if (s.touching() && s.rest > 0) return s.rest;
  return (s.flags & kContactApart) != 0 ? c.distance : std::min(c.distance, r);
}

ContactKinematics contact_kinematics(const Particles& p, const Contacts& c, std::size_t k, double dt) {
  const Vec3 d = pair_vector(p, c.list, k);
  const double r = d.norm();
  const auto i = static_cast<std::size_t>(c.list.i[k]);
  const auto j = static_cast<std::size_t>(c.list.j[k]);
  // Coincident centres have no direction: the overlap is then the whole distance, along x (never reached
  // in practice, the contact pushes the particles apart long before).
  const Vec3 n = r > 0 ? Vec3(d / r) : Vec3(Vec3::UnitX());
  return {n, rest_distance(c, k, r) - r, Vec3((p.v[j] - p.v[i]) * dt)};
}

// The rotation of particle k's block (identity before any block rotation was measured).
Eigen::Quaterniond block_rotation_of(const Particles& p, std::size_t k) {
  if (p.block_rotation.empty()) return Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond& q = p.block_rotation[p.block_of[k]];
  return q.coeffs().squaredNorm() == 0 ? Eigen::Quaterniond::Identity() : q;
}

// How far the rock of listed pair k's two particles has passed into each other (dist: their distance), m.
// For a pair that faces one joint from its two sides, across the joint: each particle's face lies its gap
// from its centre along its face normal (turned with its block), and the pair overlaps by the sum of the
// gaps less their distance along that normal (the larger of the two normals' measures), but by no more than
// the spheres' d - dist. Near a joint oblique to the lattice, particles lie within a few hundredths of d of
// its plane, and two of them sliding past each other along it come as close as the sum of their gaps while
// no rock passes the joint (the jointed slope's 80-degree joints: pairs 0.52 d apart after 0.5 d of slip,
// their joint bonds still holding the faces apart). Any other pair: d - dist.
double interpenetration(const Particles& p, const Contacts& c, std::size_t k, double dist) {
  const double spheres = c.distance - dist;
  if (!c.list.facing[k] || !c.facing.any()) return spheres;
  const auto i = static_cast<std::size_t>(c.list.i[k]);
  const auto j = static_cast<std::size_t>(c.list.j[k]);
  const auto& f = c.facing;
  const Vec3 r = pair_vector(p, c.list, k);
  const double gaps = f.gap[i] + f.gap[j];
  const double across_i = gaps - r.dot(block_rotation_of(p, i) * f.normal[i]);
  const double across_j = gaps + r.dot(block_rotation_of(p, j) * f.normal[j]);
  return std::min(spheres, std::max(across_i, across_j));
}

// How much deeper than its particle's facing contact was at its last evaluation (0 when it was not
// touching) a partner's overlap may be, in particle sizes. The overlap of a facing contact is measured from
// the two particles' distances to the joint, which holds for faces that still lie on each other. A contact
// starts either at a hand-over (the particle's last joint bond was released while its faces touched: the
// overlap is that bond's elastic closure, which the contact carries on without a jump) or by approach from
// apart (overlap near 0), and from step to step it changes by the particles' motion in one step; a block
// sliding along its joint meets each next partner at the same overlap. An elastic closure of 0.05 d is a
// normal stress of 0.05 kn d, e.g. 10 GPa for the jointed slope's kn = 400 GPa/m at d = 5 mm (1e4 times its
// largest stress at 400 g); the hand-over tests close by 1e-4 d or less. A candidate deeper than that is not
// across a face from the particle: it is a fragment whose faces are no longer where the joint left them, or
// a particle nearly beside it rather than in front (the jointed slope at d = 10 mm found one at 0.61 d
// between particles 1.0004 d apart, which as spheres did not touch: its 100 J spring exploded the
// collapse). Such a pair meets as a sphere contact, which starts where it is and pushes in any direction.
constexpr double kFacingDeeperAtMost = 0.05;

// The facing contact of particle i (model/contacts.hpp FacingContacts): its partner (the other side's
// particle nearest to it in the plane of its face, within one particle size aside; -1 for none), the
// kinematics and the properties (the joint's, for the particle's area).
struct Facing {
  Index partner = -1;
  ContactKinematics k{};
  ContactProperties props{};
};

Facing facing_of(const Particles& p, const Contacts& c, std::size_t i, double dt) {
  const auto& f = c.facing;
  Facing out;
  if (f.active_bonds[i] != 0 || f.normal[i] == Vec3::Zero()) return out;
  const Vec3 n = block_rotation_of(p, i) * f.normal[i];
  const Vec3 xi = p.x0[i] + p.u[i];
  const double d2 = c.facing_reach * c.facing_reach / (1.25 * 1.25);  // (one particle size)^2
  const ContactState& own = f.state[i];  // rest: the overlap of its last evaluation, while touching
  const double deepest =
      (own.touching() ? std::max(own.rest, 0.0) : 0.0) + kFacingDeeperAtMost * c.particle_size;
  double best = d2;
  std::size_t best_pair = 0;
  for (std::size_t s = f.begin[i]; s < f.begin[i + 1]; ++s) {
    const std::size_t k = f.pairs[s];
    const auto j = static_cast<std::size_t>(c.list.i[k] == static_cast<Index>(i) ? c.list.j[k] : c.list.i[k]);
    const Vec3 r = p.x0[j] + p.u[j] - xi;
    if (r.dot(n) <= 0) continue;  // behind its face (a turned block's face): not a partner across it
    // The two faces must still be parallel (within 14 degrees, cos = 0.97): the overlap from the two
    // particles' distances to the joint holds for faces that still lie on each other; a block turned away
    // from its joint (toppling) or onto another face meets the other side through sphere contacts, which
    // start without a force where they are (ContactState::rest).
    if (n.dot(block_rotation_of(p, j) * f.normal[j]) > -0.97) continue;
    if (f.gap[i] + f.gap[j] - r.dot(n) > deepest) continue;  // not across a face from i (kFacingDeeperAtMost)
    const Vec3 t = r - r.dot(n) * n;
    const double t2 = t.squaredNorm();
    if (t2 < best || (t2 == best && out.partner >= 0 && static_cast<Index>(j) < out.partner)) {
      best = t2;
      best_pair = k;
      out.partner = static_cast<Index>(j);
    }
  }
  if (out.partner < 0) return out;
  const auto j = static_cast<std::size_t>(out.partner);
  const Vec3 r = p.x0[j] + p.u[j] - xi;
  out.k = {n, f.gap[i] + f.gap[j] - r.dot(n), Vec3((p.v[j] - p.v[i]) * dt)};
  const ContactProperties& whole = c.properties[c.list.property[best_pair]];
  const double share = f.area[i] / c.face_area;
  out.props = {whole.kn * share, whole.ks * share, whole.tan_friction};
  return out;
}

// The facing contacts' forces: evaluated per particle in parallel, added in particle order.
void add_facing_forces(Particles& p, Contacts& c, double dt, std::vector<double>* magnitude,
                       ContactCounts& counts) {
  auto& f = c.facing;
  const std::size_t n = p.x0.size();
  std::vector<Vec3> force(n, Vec3::Zero());
  std::vector<double> overlap(n, 0.0), centres(n, 0.0);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const Facing fc = facing_of(p, c, i, dt);
    f.partner[i] = fc.partner;
    if (fc.partner < 0) {
      f.state[i] = ContactState{};
      continue;
    }
    const ContactResponse r = LinearCoulombContact::respond(fc.props, fc.k, f.state[i]);
    f.state[i] = r.state;
    if (r.state.touching()) f.state[i].rest = fc.k.overlap;  // for the next partner search
    force[i] = r.force;
    overlap[i] = fc.k.overlap;
    const auto j = static_cast<std::size_t>(fc.partner);
    centres[i] = c.distance - ((p.x0[j] + p.u[j]) - (p.x0[i] + p.u[i])).norm();
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!f.state[i].touching()) continue;
    const auto j = static_cast<std::size_t>(f.partner[i]);
    add_pair_force(p, i, j, force[i], magnitude);
    ++counts.touching;
    counts.sliding += f.state[i].sliding() ? 1 : 0;
    counts.max_overlap = std::max(counts.max_overlap, overlap[i]);
    c.max_push = std::max(c.max_push, overlap[i]);  // a facing contact pushes with all its overlap
    c.max_centre_overlap = std::max(c.max_centre_overlap, centres[i]);
  }
}

}  // namespace

ContactCounts add_contact_forces(Particles& p, Contacts& c, double dt, std::vector<double>* magnitude) {
  auto& l = c.list;
  const std::size_t n = l.size();
  std::vector<Vec3> force(n);
  std::vector<double> overlap(n), push(n), centres(n);
  ContactCounts counts;
  if (c.facing.any()) add_facing_forces(p, c, dt, magnitude, counts);
  const auto& partner = c.facing.partner;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t k = 0; k < n; ++k) {
    // A facing pair that is one particle's facing contact acts through it; any other pair (facing pairs
    // whose particles face elsewhere, a turned block's corner) is a sphere contact.
    if (l.facing[k] && (partner[static_cast<std::size_t>(l.i[k])] == l.j[k] ||
                        partner[static_cast<std::size_t>(l.j[k])] == l.i[k])) {
      l.state[k] = ContactState{};
      continue;
    }
    // A pair that approached from beyond the contact distance touches there; one first seen inside it
    // (a face turned away from the joint it faced, bodies placed overlapping) touches where it is, without
    // a force, and pushes back only as it comes closer.
    const ContactKinematics ck = contact_kinematics(p, c, k, dt);
    const double dist = pair_vector(p, l, k).norm(), rest = ck.overlap + dist;
    const ContactResponse r = LinearCoulombContact::respond(c.properties[l.property[k]], ck, l.state[k]);
    l.state[k] = r.state;
    if (r.state.touching())
      l.state[k].rest = rest;
    else if (dist >= c.distance)
      l.state[k].flags = kContactApart;
    else  // inside, not pushing: touching at its distance now
      l.state[k] = ContactState{Vec3::Zero(), kContactTouching, dist};
    force[k] = r.force;
    overlap[k] = interpenetration(p, c, k, dist);
    centres[k] = c.distance - dist;
    push[k] = ck.overlap;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!l.state[k].touching()) continue;
    const auto i = static_cast<std::size_t>(l.i[k]);
    const auto j = static_cast<std::size_t>(l.j[k]);
    add_pair_force(p, i, j, force[k], magnitude);
    ++counts.touching;
    counts.sliding += l.state[k].sliding() ? 1 : 0;
    counts.max_overlap = std::max(counts.max_overlap, overlap[k]);
    c.max_push = std::max(c.max_push, push[k]);
    c.max_centre_overlap = std::max(c.max_centre_overlap, centres[k]);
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
    counts.max_overlap =
        std::max(counts.max_overlap, interpenetration(p, c, k, pair_vector(p, c.list, k).norm()));
  }
  if (c.facing.any())
    for (std::size_t i = 0; i < p.x0.size(); ++i) {
      if (!c.facing.state[i].touching()) continue;
      ++counts.touching;
      counts.sliding += c.facing.state[i].sliding() ? 1 : 0;
      const Facing fc = facing_of(p, c, i, 0.0);
      if (fc.partner >= 0) counts.max_overlap = std::max(counts.max_overlap, fc.k.overlap);
    }
  return counts;
}

double contact_energy(const Particles& p, const Contacts& c) {
  double e = deterministic_sum(c.list.size(), [&](std::size_t k) {
    const double r = pair_vector(p, c.list, k).norm();
    return LinearCoulombContact::energy(c.properties[c.list.property[k]], rest_distance(c, k, r) - r,
                                        c.list.state[k]);
  });
  if (c.facing.any())
    e += deterministic_sum(p.x0.size(), [&](std::size_t i) {
      if (!c.facing.state[i].touching()) return 0.0;
      const Facing fc = facing_of(p, c, i, 0.0);
      return fc.partner < 0 ? 0.0 : LinearCoulombContact::energy(fc.props, fc.k.overlap, c.facing.state[i]);
    });
  return e;
}

std::vector<FacingForce> facing_forces(const Particles& p, const Contacts& c) {
  std::vector<FacingForce> out;
  if (!c.facing.any()) return out;
  for (std::size_t i = 0; i < p.x0.size(); ++i) {
    const auto& s = c.facing.state[i];
    if (!s.touching()) continue;
    const Facing fc = facing_of(p, c, i, 0.0);
    if (fc.partner < 0) continue;
    out.push_back({static_cast<Index>(i), fc.partner, fc.k.n,
                   -fc.props.kn * std::max(0.0, fc.k.overlap) * fc.k.n + s.shear, s.sliding()});
  }
  return out;
}

Vec3 contact_force(const Particles& p, const Contacts& c, std::size_t k) {
  const auto& s = c.list.state[k];
  if (!s.touching()) return Vec3::Zero();
  const Vec3 d = pair_vector(p, c.list, k);
  const double r = d.norm();
  const Vec3 n = r > 0 ? Vec3(d / r) : Vec3(Vec3::UnitX());
  return -c.properties[c.list.property[k]].kn * std::max(0.0, rest_distance(c, k, r) - r) * n + s.shear;
}

}  // namespace dlsm
