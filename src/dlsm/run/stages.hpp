// Stages: what a stage inherits from the one before, the conditions it imposes on the solver, the material
// and joint values it changes, and how many steps it plans.
#pragma once

#include <string>
#include <vector>

#include "dlsm/io/case.hpp"
#include "dlsm/model/model.hpp"
#include "dlsm/solver/conditions.hpp"

namespace dlsm {

// Stage conditions after inheritance: what a stage does not set, it keeps from the previous one.
struct StageConditions {
  Vec3 gravity = Vec3::Zero();
  TimeFunction gravity_scale;
  Damping damping;
  std::vector<io::FixSpec> fixes;
  std::vector<io::PressureSpec> pressures;

  // The conditions of stage st, which starts from these.
  void inherit(const io::StageSpec& st);
};

// The solver's conditions of a stage: selections resolved on the model (InputError for one with no
// particle), pressures as forces on the face particles (tributary area = cell face).
Conditions make_conditions(const Model& m, const StageConditions& s);

// Applies a stage's material and joint changes (Material::params() and the laws' own tables) and rebuilds the
// laws and masses they affect.
void apply_stage_changes(Model& m, const io::StageSpec& st);

// How a stage ends.
// kScript: ended by the caller of Run::stop_stage (a script).
enum class StageEnd { kSteps, kDuration, kUntilRatio, kMaxSteps, kStalled, kScript };
std::string to_string(StageEnd e);

struct StagePlan {
  long long planned = -1;              // steps by `steps` or `duration`; -1 when the stage ends on the ratio
  long long limit = 0;                 // steps at most (planned, or max_steps)
  StageEnd end = StageEnd::kMaxSteps;  // how it ends if it runs to `limit`
};
StagePlan plan_stage(const io::StageSpec& st, double dt);

}  // namespace dlsm
