#include "dlsm/model/model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "dlsm/core/error.hpp"
#include "dlsm/physics/kernels.hpp"
#include "dlsm/physics/stiffness.hpp"

namespace dlsm {

void Model::update_materials() {
  for (std::size_t k = 0; k < laws.size(); ++k) {
    const auto& a = materials[static_cast<std::size_t>(law_pairs[k].first)];
    const auto& b = materials[static_cast<std::size_t>(law_pairs[k].second)];
    const auto sa = spring_stiffness(a.E, a.nu, constants.alpha);
    const auto sb = spring_stiffness(b.E, b.nu, constants.alpha);
    laws[k] = ElastoBrittle{series(sa.kn, sb.kn), series(sa.ks, sb.ks), std::min(a.un_star, b.un_star),
                            std::min(a.us_star, b.us_star)};
  }
  auto& p = particles;
  for (Index i = 0; i < p.size(); ++i) {
    const auto& mat = materials[static_cast<std::size_t>(bodies[p.body[static_cast<std::size_t>(i)]].material)];
    p.mass[static_cast<std::size_t>(i)] = mat.density * p.volume[static_cast<std::size_t>(i)];
  }
}

Model build_model(const LatticeSpec& lattice, std::vector<Material> materials, std::vector<Body> bodies) {
  Model m;
  m.lattice = lattice;
  m.constants = lattice_constants(lattice);
  m.materials = std::move(materials);
  m.bodies = std::move(bodies);
  DLSM_CHECK(!m.bodies.empty(), "model without bodies");
  DLSM_CHECK(m.bodies.size() < 65535, "too many bodies");

  Vec3 lo = m.bodies[0].shape.lo, hi = m.bodies[0].shape.hi;
  for (const auto& b : m.bodies) {
    lo = lo.cwiseMin(b.shape.lo);
    hi = hi.cwiseMax(b.shape.hi);
  }
  // One lattice for the whole model, anchored at the lower corner of the union of the bodies' boxes,
  // so touching bodies share lattice planes.
  const auto pts = lattice_points(lattice, lo, lo, hi);
  const double tol = 1e-9 * lattice.d;
  std::vector<Vec3> x0;
  std::vector<std::uint16_t> body_of;
  x0.reserve(pts.size());
  body_of.reserve(pts.size());
  for (const auto& x : pts) {
    for (std::size_t b = 0; b < m.bodies.size(); ++b) {
      if (m.bodies[b].shape.contains(x, tol)) {
        x0.push_back(x);
        body_of.push_back(static_cast<std::uint16_t>(b));
        break;
      }
    }
  }
  for (auto& b : m.bodies) {
    b.count = 0;
    b.lo = Vec3::Constant(kInf);
    b.hi = Vec3::Constant(-kInf);
  }
  for (std::size_t k = 0; k < x0.size(); ++k) {
    auto& b = m.bodies[body_of[k]];
    ++b.count;
    b.lo = b.lo.cwiseMin(x0[k]);
    b.hi = b.hi.cwiseMax(x0[k]);
  }
  for (const auto& b : m.bodies)
    if (b.count == 0)
      throw InputError(fmt::format(
          "body '{}' contains no particles: its shape (box [{}, {}, {}]-[{}, {}, {}] with {} half-space cuts) "
          "holds no lattice point of particle size {} (expected a body larger than the particle size, "
          "not hidden behind an earlier body)",
          b.name, b.shape.lo.x(), b.shape.lo.y(), b.shape.lo.z(), b.shape.hi.x(), b.shape.hi.y(), b.shape.hi.z(),
          b.shape.cuts.size(), lattice.d));

  auto& p = m.particles;
  p.resize(static_cast<Index>(x0.size()));
  for (std::size_t k = 0; k < x0.size(); ++k) {
    p.gid[k] = static_cast<GlobalId>(k);
    p.x0[k] = x0[k];
    p.body[k] = body_of[k];
    p.volume[k] = m.constants.volume;
  }
  m.lo = m.bodies[0].lo;
  m.hi = m.bodies[0].hi;
  for (const auto& b : m.bodies) {
    m.lo = m.lo.cwiseMin(b.lo);
    m.hi = m.hi.cwiseMax(b.hi);
  }

  m.bonds = generate_bonds(p.x0, m.constants.bond_radius, lattice.d);
  // One law per material pair present.
  std::map<std::pair<int, int>, std::uint8_t> law_of;
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    int a = m.bodies[p.body[static_cast<std::size_t>(m.bonds.i[e])]].material;
    int c = m.bodies[p.body[static_cast<std::size_t>(m.bonds.j[e])]].material;
    if (a > c) std::swap(a, c);
    auto it = law_of.find({a, c});
    if (it == law_of.end()) {
      DLSM_CHECK(law_of.size() < 255, "too many material pairs");
      it = law_of.emplace(std::make_pair(a, c), static_cast<std::uint8_t>(m.law_pairs.size())).first;
      m.law_pairs.emplace_back(a, c);
    }
    m.bonds.law[e] = it->second;
  }
  m.laws.resize(m.law_pairs.size());
  m.update_materials();
  color_bonds(m.bonds, p.size());
  compute_moment_inverse(p, m.bonds);
  return m;
}

}  // namespace dlsm
