#include "dlsm/run/stages.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

#include "dlsm/core/log.hpp"

namespace dlsm {

void StageConditions::inherit(const io::StageSpec& st) {
  if (st.gravity) gravity = *st.gravity;
  if (st.gravity_scale) gravity_scale = *st.gravity_scale;
  if (st.damping) damping = *st.damping;
  if (st.fixes) fixes = *st.fixes;
  if (st.pressures) pressures = *st.pressures;
}

namespace {

// The area each particle of a pressure face carries. Cubic II: its cell face d^2 (every layer of a box holds
// the same particles, and they tile the face). bcc: a^2 per particle of a full (100) layer, but where a side
// of the box is not a whole number of cells a, the outer layer holds one row more than the next layer (the
// other sublattice, a/2 inside) along that side: the lattice's cross-section is then the mean of the two
// layers, (N1 + N2) a^2 / 2, and a face carrying N1 a^2 would load the body with up to 2 a / L more than
// p times its cross-section (8 % at L = 10 m, d = 0.5 m). The face's particles carry that mean instead, so
// the stress in the body is the pressure.
double tributary_area(const Model& m, const io::Selection& sel, const std::vector<Index>& face) {
  const auto sub = lattice_kind(m.lattice.type).sublattices(m.lattice.d);
  if (sub.size() < 2 || face.empty()) return m.constants.face_area;
  const auto& p = m.particles;
  const int axis = sel.axis;
  const double outer = p.x0[static_cast<std::size_t>(face.front())][axis];
  const double next = outer - sel.side * 0.5 * sub[0].spacing, tol = m.constants.face_layer;
  const std::uint16_t none = std::numeric_limits<std::uint16_t>::max();
  std::uint16_t body = none;
  for (std::size_t b = 0; b < m.bodies.size(); ++b)
    if (!sel.body.empty() && m.bodies[b].name == sel.body) body = static_cast<std::uint16_t>(b);
  std::size_t n2 = 0;
  for (Index i = 0; i < p.n_owned; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if ((body == none || p.body[k] == body) && std::abs(p.x0[k][axis] - next) < tol) ++n2;
  }
  const double n1 = static_cast<double>(face.size());
  return m.constants.face_area * (n1 + static_cast<double>(n2)) / (2.0 * n1);
}

}  // namespace

Conditions make_conditions(const Model& m, const StageConditions& s) {
  Conditions c;
  c.gravity = s.gravity;
  c.gravity_scale = s.gravity_scale;
  c.damping = s.damping;
  for (const auto& f : s.fixes)
    c.constraints.push_back({io::select(m, f.selection), f.mask, f.velocity, f.scale});
  for (const auto& pr : s.pressures) {
    PointLoads loads;
    loads.particles = io::select(m, pr.selection);
    Vec3 outward = Vec3::Zero();
    outward[pr.selection.axis] = pr.selection.side;
    const Vec3 f = -pr.value * tributary_area(m, pr.selection, loads.particles) * outward;
    loads.force.assign(loads.particles.size(), f);
    loads.scale = pr.scale;
    c.loads.push_back(std::move(loads));
  }
  return c;
}

void apply_stage_changes(Model& m, const io::StageSpec& st) {
  if (!st.material_changes.empty()) {
    for (auto& mat : m.materials) {
      auto it = st.material_changes.find(mat.name);
      if (it == st.material_changes.end()) continue;
      apply_changes(Material::params(), mat, it->second.common);
      visit_params<ContinuumLaws>(
          mat.law, [&](const auto& table, auto& p) { apply_changes(table, p, it->second.law); });
    }
    m.update_materials();
  }
  if (!st.joint_changes.empty()) {
    for (auto& jt : m.joints) {
      auto it = st.joint_changes.find(jt.name);
      if (it == st.joint_changes.end()) continue;
      visit_params<JointLaws>(jt.params, [&](const auto& table, auto& p) {
        apply_changes(table, p, it->second);
        std::string values;
        for (const auto& d : table)
          values += fmt::format("{}{} = {}", values.empty() ? "" : ", ", d.key, p.*d.member);
        log::info("stage '{}': joint '{}' now {}", st.name, jt.name, values);
      });
    }
    m.update_joint_laws();
  }
}

std::string to_string(StageEnd e) {
  switch (e) {
    case StageEnd::kSteps:
      return "steps";
    case StageEnd::kDuration:
      return "duration";
    case StageEnd::kUntilRatio:
      return "until_ratio";
    case StageEnd::kMaxSteps:
      return "max_steps";
    case StageEnd::kStalled:
      return "stalled";
    case StageEnd::kScript:
      return "script";
  }
  return "?";
}

StagePlan plan_stage(const io::StageSpec& st, double dt) {
  StagePlan p;
  if (st.steps) p.planned = *st.steps;
  if (st.duration) {
    const long long by_time = static_cast<long long>(std::ceil(*st.duration / dt - 1e-9));
    p.planned = p.planned < 0 ? by_time : std::min(p.planned, by_time);
  }
  p.limit = p.planned >= 0 ? p.planned : st.max_steps;
  if (p.planned >= 0)
    p.end = st.steps && (!st.duration || p.planned == *st.steps) ? StageEnd::kSteps : StageEnd::kDuration;
  return p;
}

}  // namespace dlsm
