#include "dlsm/run/stages.hpp"

#include <cmath>

#include "dlsm/core/log.hpp"

namespace dlsm {

void StageConditions::inherit(const io::StageSpec& st) {
  if (st.gravity) gravity = *st.gravity;
  if (st.gravity_scale) gravity_scale = *st.gravity_scale;
  if (st.damping) damping = *st.damping;
  if (st.fixes) fixes = *st.fixes;
  if (st.pressures) pressures = *st.pressures;
}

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
    // Tributary area: each surface particle carries the area of its lattice cell face.
    const Vec3 f = -pr.value * m.constants.face_area * outward;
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
