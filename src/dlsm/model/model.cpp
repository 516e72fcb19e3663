#include "dlsm/model/model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/joints/cutting.hpp"
#include "dlsm/laws/stiffness.hpp"
#include "dlsm/model/bond_search.hpp"
#include "dlsm/model/moments.hpp"
#include "dlsm/model/slabs.hpp"
#include "dlsm/model/surface.hpp"

namespace dlsm {

const ParamTable<Material>& Material::params() {
  static const ParamTable<Material> table{
      {"E", &Material::E, std::nullopt, positive(), "Pa", "Young's modulus"},
      {"nu", &Material::nu, std::nullopt, in_range(-1.0, 0.5, true, true), "", "Poisson's ratio",
       "nu > 0.25 gives negative shear springs (ks < 0, a warning)"},
      {"density", &Material::density, std::nullopt, positive(), "kg/m^3", "density",
       "particle mass = density x cell volume"}};
  return table;
}

void Model::update_materials() {
  with_continuum_laws(*this, [&](auto& table) {
    using Law = typename std::decay_t<decltype(table)>::value_type;
    using P = typename Law::Params;
    for (std::size_t k = 0; k < table.size(); ++k) {
      const auto& a = materials[static_cast<std::size_t>(law_pairs[k].first)];
      const auto& b = materials[static_cast<std::size_t>(law_pairs[k].second)];
      const auto& pair = law_pairs[k];
      // Off the free faces kn_factor = 1 and ks_added = 0 exactly: kn * 1.0 and ks + kn * 0.0 are kn and ks,
      // the springs of a bulk bond bit for bit.
      auto springs = [&](const Material& mat) {
        const SpringStiffness s = spring_stiffness(mat.E, mat.nu, constants.alpha);
        return pair.weight * SpringStiffness{s.kn * pair.kn_factor, s.ks + s.kn * pair.ks_added};
      };
      table[k] = Law::between(springs(a), std::get<P>(a.law), springs(b), std::get<P>(b.law));
    }
  });
  auto& p = particles;
  for (Index i = 0; i < p.size(); ++i) {
    const auto& mat =
        materials[static_cast<std::size_t>(bodies[p.body[static_cast<std::size_t>(i)]].material)];
    p.mass[static_cast<std::size_t>(i)] = mat.density * p.volume[static_cast<std::size_t>(i)];
  }
}

void Model::update_joint_laws() {
  // Law index k of a group is the k-th joint of that law.
  for_each_group(joint_groups, [&](auto& g) {
    using Law = typename std::decay_t<decltype(g)>::Law;
    g.laws.clear();
    for (const auto& jt : joints)
      if (const auto* p = std::get_if<typename Law::Params>(&jt.params)) g.laws.emplace_back(*p);
  });
}

std::size_t Model::joint_bond_count() const {
  std::size_t n = 0;
  for_each_group(joint_groups, [&](const auto& g) { n += g.size(); });
  return n;
}

namespace {

// The smallest joint the lattice always resolves: a disc of radius one particle size cuts at least one bond
// wherever it lies (the largest disc that can fall between the bonds of a cubic II lattice, in a layer of
// particles, has radius d / sqrt(2); CuttingSmallJoints.* in tests/joints/cutting_test.cpp).
std::string size_advice(const Model& m, double area) {
  const double d = m.lattice.d, radius = std::sqrt(area / std::numbers::pi);
  return fmt::format(
      "its area inside the model, {:.4g} m^2, is that of a disc of radius {:.4g} m, and a joint of radius "
      "below lattice.particle_size = {:.4g} m can fall between the bonds: use lattice.particle_size <= "
      "{:.4g} "
      "m, or a joint of radius >= {:.4g} m",
      area, radius, d, radius, d);
}

// Stops for a joint that cuts no bond and warns when its bonds do not represent its area inside the model,
// naming the cause and what to change.
void report_joint(const Model& m, const Joint& jt) {
  const double d = m.lattice.d;
  const bool small = jt.area_in_model < std::numbers::pi * d * d;
  if (jt.bonds_cut == 0)
    throw InputError(fmt::format(
        "joint '{}' cuts no bond: none of its {} triangles crosses a bond between two particles ({})",
        jt.name, jt.triangles,
        small && jt.area_in_model > 0
            ? size_advice(m, jt.area_in_model)
            : fmt::format(
                  "expected a surface that passes between particle centres inside the model, box [{}, "
                  "{}, {}]-[{}, {}, {}]",
                  m.box_lo.x(), m.box_lo.y(), m.box_lo.z(), m.box_hi.x(), m.box_hi.y(), m.box_hi.z())));
  const double lost = 1.0 - jt.represented_area / jt.area_in_model;
  if (std::abs(lost) > 0.01) {
    std::string cause;
    if (jt.surfaces_without_bonds > 0)
      cause += fmt::format(
          "; {} of its {} surfaces cut no bond (a surface smaller than the lattice resolves "
          "or where the model has no particles; for the smallest: a joint of radius below "
          "lattice.particle_size = {:.4g} m can fall between the bonds)",
          jt.surfaces_without_bonds, jt.surfaces.size(), d);
    if (jt.lost_area > 0)
      cause += fmt::format(
          "; {:.6g} m^2 of it is where the model has no particles (between bodies, or between "
          "a body's faces and the box): triangles at least half a bond across that cut no bond "
          "(restrict the joint to the bodies it divides)",
          jt.lost_area);
    if (jt.represented_area > jt.area_in_model) cause += "; its triangles reach outside the model's box";
    log::warn(
        "joint '{}': its bonds represent {:.6g} m^2 (sum of A^D), {:+.1f} % of its {:.6g} m^2 inside the "
        "model{}",
        jt.name, jt.represented_area, -100.0 * lost, jt.area_in_model, cause);
  }
  log::info(
      "joint '{}': {} triangles, {} bonds cut, represented area {:.6g} m^2 (area inside the model {:.6g} "
      "m^2{})",
      jt.name, jt.triangles, jt.bonds_cut, jt.represented_area, jt.area_in_model,
      (jt.pooled_triangles > 0
           ? fmt::format(
                 "; {} triangles narrower than the lattice, their area spread evenly over their bonds",
                 jt.pooled_triangles)
           : std::string()) +
          (jt.kept_around_edges > 0
               ? fmt::format("; {} bonds from rock to rock through a corner where its faces meet left intact",
                             jt.kept_around_edges)
               : std::string()));
}

// Moves the continuum bonds cut by a joint triangle into the joint bond groups.
void cut_joints(Model& m) {
  auto& b = m.bonds;
  std::vector<joints::JointSurface> surfaces;
  std::vector<std::size_t> owner;
  for (std::size_t k = 0; k < m.joints.size(); ++k)
    for (const auto& s : m.joints[k].surfaces) {
      surfaces.push_back(s);
      owner.push_back(k);
    }
  const auto cut = joints::cut_bonds(m.particles.x0, b.i, b.j, surfaces);
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    auto& jt = m.joints[owner[s]];
    jt.triangles += cut.joints[s].triangles;
    jt.bonds_cut += cut.joints[s].bonds_cut;
    jt.represented_area += cut.joints[s].represented_area;
    jt.triangles_without_bonds += cut.joints[s].triangles_without_bonds;
    jt.pooled_triangles += cut.joints[s].pooled_triangles;
    jt.kept_around_edges += cut.joints[s].kept_around_edges;
    if (cut.joints[s].bonds_cut > 0) jt.lost_area += cut.joints[s].lost_area;
    if (cut.joints[s].bonds_cut == 0 && cut.joints[s].triangle_area > 0) ++jt.surfaces_without_bonds;
    jt.area_in_model += joints::area_inside_box(surfaces[s].triangles, m.box_lo, m.box_hi);
  }
  // Law index of each joint within its group: the k-th joint of that law.
  std::vector<std::uint16_t> law_index(m.joints.size());
  std::vector<std::uint16_t> per_law(JointLaws::size, 0);
  for (std::size_t k = 0; k < m.joints.size(); ++k) law_index[k] = per_law[m.joints[k].law()]++;

  // The kept continuum bonds are compacted in place (keeping their order), the cut ones appended to
  // their joint group.
  std::size_t kept = 0;
  for (std::size_t e = 0; e < b.size(); ++e) {
    if (cut.joint[e] < 0) {
      b.i[kept] = b.i[e];
      b.j[kept] = b.j[e];
      b.dir[kept] = b.dir[e];
      b.law[kept] = b.law[e];
      b.state[kept] = b.state[e];
      ++kept;
      continue;
    }
    const std::size_t k = owner[static_cast<std::size_t>(cut.joint[e])];
    with_group(m.joint_groups, m.joints[k].law(), [&](auto& g) {
      g.i.push_back(b.i[e]);
      g.j.push_back(b.j[e]);
      g.joint.push_back(static_cast<std::uint16_t>(k));
      g.law.push_back(law_index[k]);
      g.triangle.push_back(cut.triangle[e]);
      g.normal.push_back(cut.normal[e]);
      g.area.push_back(cut.area[e]);
      g.crossing.push_back(cut.crossing[e]);
      g.state.emplace_back();
    });
  }
  for (auto* arr : {&b.i, &b.j}) {
    arr->resize(kept);
    arr->shrink_to_fit();
  }
  b.dir.resize(kept);
  b.dir.shrink_to_fit();
  for (auto* arr : {&b.law, &b.state}) {
    arr->resize(kept);
    arr->shrink_to_fit();
  }

  for (const auto& jt : m.joints) report_joint(m, jt);
}

template <class Group>
void slab_joint_bonds(Group& g, Index n) {
  std::vector<std::uint32_t> order;
  g.slabs = slab_partition(g.i, g.j, n, order);
  apply_order(g.i, order);
  apply_order(g.j, order);
  apply_order(g.joint, order);
  apply_order(g.law, order);
  apply_order(g.triangle, order);
  apply_order(g.normal, order);
  apply_order(g.area, order);
  apply_order(g.crossing, order);
  apply_order(g.state, order);
}

// An empty table of n laws of the one continuum law all materials use.
ContinuumLawTable continuum_law_table(const std::vector<Material>& materials, std::size_t n) {
  DLSM_CHECK(!materials.empty(), "model without materials");
  const std::size_t law = materials.front().law.index();
  for (const auto& mat : materials)
    if (mat.law.index() != law)
      throw InputError(fmt::format(
          "materials.{}.law = \"{}\": expected the continuum law of every other material (materials.{}.law = "
          "\"{}\"); the materials of one case share one continuum law",
          mat.name, mat.law_name(), materials.front().name, materials.front().law_name()));
  ContinuumLawTable table;
  ContinuumLaws::for_each([&](auto type, std::size_t k) {
    if (k == law) table.template emplace<std::vector<typename decltype(type)::type>>(n);
  });
  return table;
}

}  // namespace

namespace {

// The lattice points of the model, each with the first body that contains it, in lattice order. One lattice
// for the whole model, anchored at the lower corner of the union of the bodies' boxes, so touching bodies
// share lattice planes. Counts each body's particles and their bounding box.
void place_particles(Model& m, std::vector<Vec3>& x0, std::vector<std::uint16_t>& body_of) {
  const double tol = 1e-9 * m.lattice.d;
  {
    std::vector<std::pair<Vec3, Vec3>> boxes;
    for (const auto& b : m.bodies) boxes.emplace_back(b.shape.lo, b.shape.hi);
    const auto pts = lattice_points(m.lattice, m.box_lo, boxes);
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
  }  // pts freed here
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
      throw InputError(
          fmt::format("body '{}' contains no particles: its shape (box [{}, {}, {}]-[{}, {}, {}] with {} "
                      "half-space cuts) "
                      "holds no lattice point of particle size {} (expected a body larger than the particle "
                      "size, not hidden "
                      "behind an earlier body)",
                      b.name, b.shape.lo.x(), b.shape.lo.y(), b.shape.lo.z(), b.shape.hi.x(), b.shape.hi.y(),
                      b.shape.hi.z(), b.shape.cuts.size(), m.lattice.d));
}

void fill_particles(Model& m, std::vector<Vec3>& x0, std::vector<std::uint16_t>& body_of) {
  auto& p = m.particles;
  p.resize(static_cast<Index>(x0.size()));
  for (std::size_t k = 0; k < x0.size(); ++k) {
    p.gid[k] = static_cast<GlobalId>(k);
    p.x0[k] = x0[k];
    p.body[k] = body_of[k];
    p.volume[k] = m.constants.volume;
  }
  // Freed before the bond generation, where the build peaks (50 B a particle).
  std::vector<Vec3>().swap(x0);
  std::vector<std::uint16_t>().swap(body_of);
  m.lo = m.bodies[0].lo;
  m.hi = m.bodies[0].hi;
  for (const auto& b : m.bodies) {
    m.lo = m.lo.cwiseMin(b.lo);
    m.hi = m.hi.cwiseMax(b.hi);
  }
}

// One continuum law per pair of materials the bonds join and spring weight of the lattice (law index of every
// bond, Model::law_pairs).
void assign_material_pairs(Model& m) {
  const auto& p = m.particles;
  std::map<LawPair, std::uint8_t> law_of;
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    int a = m.bodies[p.body[static_cast<std::size_t>(m.bonds.i[e])]].material;
    int c = m.bodies[p.body[static_cast<std::size_t>(m.bonds.j[e])]].material;
    if (a > c) std::swap(a, c);
    const LawPair key{a, c, spring_weight(m.lattice, m.bonds.directions[m.bonds.dir[e]].l)};
    m.bonds.law[e] = law_pair_index(m.law_pairs, law_of, key, [](std::size_t count) {
      return fmt::format(
          "the bodies bond {} or more pairs of materials (a pair for each two materials in contact, two "
          "for a bcc lattice: nearest and second neighbours); expected at most 254 (use fewer materials)",
          count);
    });
  }
}

}  // namespace

Model build_model(const LatticeSpec& lattice, std::vector<Material> materials, std::vector<Body> bodies,
                  std::vector<Joint> joints) {
  Model m;
  m.lattice = lattice;
  m.constants = lattice_constants(lattice);
  m.materials = std::move(materials);
  m.bodies = std::move(bodies);
  m.joints = std::move(joints);
  DLSM_CHECK(!m.bodies.empty(), "model without bodies");
  if (m.bodies.size() >= 65535)
    throw InputError(
        fmt::format("{} bodies: expected at most 65534 (body indices are 16-bit)", m.bodies.size()));
  if (m.joints.size() >= 65535)
    throw InputError(
        fmt::format("{} joints: expected at most 65534 (joint indices are 16-bit)", m.joints.size()));
  m.box_lo = m.bodies[0].shape.lo;
  m.box_hi = m.bodies[0].shape.hi;
  for (const auto& b : m.bodies) {
    m.box_lo = m.box_lo.cwiseMin(b.shape.lo);
    m.box_hi = m.box_hi.cwiseMax(b.shape.hi);
  }
  {
    std::vector<Vec3> x0;
    std::vector<std::uint16_t> body_of;
    place_particles(m, x0, body_of);
    fill_particles(m, x0, body_of);
  }
  auto& p = m.particles;
  m.bonds = generate_bonds(p.x0, m.constants.bond_radius, lattice.d);
  assign_material_pairs(m);
  m.laws = continuum_law_table(m.materials, m.law_pairs.size());
  m.update_materials();
  if (!m.joints.empty()) cut_joints(m);
  if (lattice.surface_correction) {
    apply_surface_correction(m);
    m.laws = continuum_law_table(m.materials, m.law_pairs.size());
    m.update_materials();
  }
  m.update_joint_laws();
  slab_bonds(m.bonds, p.size());
  for_each_group(m.joint_groups, [&](auto& g) { slab_joint_bonds(g, p.size()); });
  compute_moment_inverse(p, m.bonds);
  return m;
}

}  // namespace dlsm
