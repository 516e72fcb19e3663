#include "dlsm/run/diagnostics.hpp"

#include "dlsm/kernels/continuum_forces.hpp"
#include "dlsm/kernels/joint_forces.hpp"
#include "dlsm/kernels/measures.hpp"
#include "dlsm/kernels/strain.hpp"
#include "dlsm/laws/stiffness.hpp"

namespace dlsm {

std::uint8_t joint_state_code(const JointFlags& s) {
  return s.open() ? 3 : s.sliding() ? 2 : s.broken() ? 1 : 0;
}

std::vector<std::pair<std::string, std::int32_t>> bond_code_legend() {
  return {{"kind 0: continuum bond", 0},
          {"kind 1: joint bond", 1},
          {"state 0: intact / elastic", 0},
          {"state 1: broken (continuum: no tension or shear; joint: lost "
           "tensile strength and cohesion)",
           1},
          {"state 2: joint sliding (at its Coulomb limit)", 2},
          {"state 3: joint open (no contact, no force)", 3}};
}

BondFrame bond_frame(Model& m, bool all_continuum) {
  const auto& p = m.particles;
  BondFrame f;
  auto add = [&](Index i, Index j, BondKindCode k, std::uint8_t st, const Vec3& force, const Vec3& n,
                 std::int32_t jt) {
    f.lines.push_back({i, j});
    f.kind.push_back(static_cast<std::uint8_t>(k));
    f.state.push_back(st);
    f.normal_force.push_back(force.dot(n));  // the force on i points to j (+n) when the bond is in tension
    f.shear_force.push_back((force - force.dot(n) * n).norm());
    f.joint.push_back(jt);
  };
  compute_strain(m.particles, m.bonds);
  compute_joint_rotations(m.particles, m.bonds, m.rotation_stencil, 0, m.particles.size());
  // Normal and shear parts along the bond's direction: the reference one in small kinematics, the current
  // bond (continuum) or the rotated joint normal (joint) in large.
  with_continuum_laws(m, [&](const auto& laws) {
    for (std::size_t e = 0; e < m.bonds.size(); ++e) {
      const bool broken = m.bonds.state[e] != kIntact;
      if (!all_continuum && !broken) continue;
      const auto [force, dx] = continuum_bond_force(p, m.bonds, laws, e);
      const Vec3& n0 = m.bonds.directions[m.bonds.dir[e]].n;
      const double len = dx.norm();
      const Vec3 n = p.large_kinematics() && len > 0 ? Vec3(dx / len) : n0;
      add(m.bonds.i[e], m.bonds.j[e], BondKindCode::kContinuum, broken ? 1 : 0, force, n, -1);
    }
  });
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      const Vec3 n =
          p.large_kinematics() ? Vec3(large_joint_kinematics(p, g, e).q * g.normal[e]) : Vec3(g.normal[e]);
      add(g.i[e], g.j[e], BondKindCode::kJoint, joint_state_code(g.state[e]), joint_bond_force(p, g, e), n,
          g.joint[e]);
    }
  });
  return f;
}

std::vector<Sym3> total_strain(const Particles& p) {
  if (p.prestrain.empty()) return p.strain.to_vector();
  std::vector<Sym3> out(p.strain.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Sym3 a = p.strain[i], &b = p.prestrain[i];
    out[i] = {a.xx + b.xx, a.yy + b.yy, a.zz + b.zz, a.yz + b.yz, a.xz + b.xz, a.xy + b.xy};
  }
  return out;
}

toml::table derived_table(const Model& m, const io::CaseSpec& c, double dt, double dt_stable) {
  toml::table d;
  d.insert("particles", static_cast<int64_t>(m.particles.size()));
  d.insert("continuum_bonds", static_cast<int64_t>(m.bonds.size()));
  d.insert("bond_slabs", static_cast<int64_t>(m.bonds.slabs.count()));
  d.insert("time_step", dt);
  d.insert("stable_time_step_estimate", dt_stable / c.safety_factor);
  d.insert("lattice_alpha", m.constants.alpha);
  d.insert("particle_volume", m.constants.volume);
  toml::table mats;
  for (const auto& mat : m.materials) {
    const auto k = spring_stiffness(mat.E, mat.nu, m.constants.alpha);
    mats.insert(mat.name,
                toml::table{{"kn", k.kn}, {"ks", k.ks}, {"particle_mass", mat.density * m.constants.volume}});
  }
  d.insert("materials", std::move(mats));
  toml::table bodies;
  for (const auto& b : m.bodies)
    bodies.insert(b.name, toml::table{{"particles", static_cast<int64_t>(b.count)}});
  d.insert("bodies", std::move(bodies));
  if (!m.joints.empty()) {
    d.insert("joint_bonds", static_cast<int64_t>(m.joint_bond_count()));
    toml::table jts;
    for (const auto& jt : m.joints)
      jts.insert(jt.name,
                 toml::table{{"law", std::string(jt.law_name())},
                             {"triangles", static_cast<int64_t>(jt.triangles)},
                             {"bonds_cut", static_cast<int64_t>(jt.bonds_cut)},
                             {"represented_area", jt.represented_area},
                             {"area_in_model", jt.area_in_model},
                             {"triangles_without_bonds", static_cast<int64_t>(jt.triangles_without_bonds)},
                             {"pooled_triangles", static_cast<int64_t>(jt.pooled_triangles)},
                             {"kept_around_edges", static_cast<int64_t>(jt.kept_around_edges)},
                             {"lost_area", jt.lost_area}});
    d.insert("joints", std::move(jts));
  }
  if (!c.dfn.reports.empty()) {
    toml::table sets;  // the generated fracture sets (written to dfn.fab)
    for (const auto& r : c.dfn.reports) {
      toml::table t{{"set_id", r.set_id},
                    {"fractures", static_cast<int64_t>(r.fractures)},
                    {"centres_in_region", static_cast<int64_t>(r.centres_in_region)},
                    {"region_volume", r.region_volume},
                    {"area_in_region", r.area_in_region},
                    {"p32", r.p32}};
      if (r.target_p32 >= 0) t.insert("target_p32", r.target_p32);
      sets.insert(r.name, std::move(t));
    }
    d.insert("dfn", std::move(sets));
  }
  return d;
}

}  // namespace dlsm
