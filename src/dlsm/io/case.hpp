// The case file: a TOML description of lattice, materials, bodies, stages and outputs. parse_case()
// validates everything (unknown keys, types, ranges) before anything is built or run.
#pragma once

#include <toml++/toml.h>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dlsm/core/params.hpp"
#include "dlsm/io/dfn_case.hpp"
#include "dlsm/laws/contact.hpp"
#include "dlsm/model/insitu.hpp"
#include "dlsm/model/model.hpp"
#include "dlsm/solver/conditions.hpp"
#include "dlsm/solver/settings.hpp"

namespace dlsm::io {

// Which particles a boundary condition, load or monitor applies to.
struct Selection {
  enum class Kind { kAll, kFace, kRegion } kind = Kind::kAll;
  int axis = 0;                               // face: 0, 1, 2 for x, y, z
  int side = 0;                               // face: -1 (min) or +1 (max)
  std::string body;                           // optional: restrict to one body (its own faces for kFace)
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // region
  std::string where;                          // key path, for messages
  std::string describe() const;
};

struct FixSpec {
  Selection selection;
  std::uint8_t mask = 0;
  Vec3 velocity = Vec3::Zero();
  TimeFunction scale;
};

struct PressureSpec {
  Selection selection;  // a face
  double value = 0;     // Pa, positive pushes into the body
  TimeFunction scale;
};

// A stage's new values for one material: of Material::params() and of its continuum law's params().
struct MaterialChange {
  ParamChanges common;
  ParamChanges law;
};

// A stage's new values for one joint, of its law's params().
using JointChange = ParamChanges;

struct StageSpec {
  std::string name;
  std::optional<double> duration;
  std::optional<long long> steps;
  std::optional<double> until_ratio;
  long long max_steps = 0;
  long long stall_steps = 50'000;  // until_ratio: steps without a 1 % fall of the ratio that end the stage
  long long check_every = 10;
  std::optional<Vec3> gravity;
  std::optional<TimeFunction> gravity_scale;
  std::optional<Damping> damping;
  std::optional<std::vector<FixSpec>> fixes;
  std::optional<std::vector<PressureSpec>> pressures;
  std::map<std::string, MaterialChange> material_changes;
  std::map<std::string, JointChange> joint_changes;
  std::optional<InitialStress> initial_stress;  // applied when the stage starts
};

struct MonitorSpec {
  std::string name;
  bool at_point = true;
  Vec3 point = Vec3::Zero();
  Selection selection;  // averaged monitor
};

struct OutputSpec {
  long long history_every = 100;
  long long snapshot_every = 0;  // steps; 0: a frame at the end of each stage only
  bool vtk = true;
  enum class Bonds { kNone, kJointsAndBroken, kAll } bonds = Bonds::kJointsAndBroken;  // bond frames
  std::vector<MonitorSpec> monitors;
};

struct CaseSpec {
  std::string title;
  LatticeSpec lattice;
  std::vector<Material> materials;
  std::vector<Body> bodies;
  std::vector<Joint> joints;
  std::uint64_t seed = 0;  // of the stochastic fracture sets
  CaseDfn dfn;             // the fractures of the joints with a `dfn` geometry, generated from `seed`
  double safety_factor = 0.5;
  Kinematics kinematics = Kinematics::kSmall;           // solver.kinematics
  JointRotation joint_rotation = JointRotation::kKept;  // solver.joint_rotation
  std::optional<ContactParams> contact;  // [contact]: new contacts (issue 15), none without the table
  std::optional<double> time_step;
  std::vector<StageSpec> stages;
  OutputSpec output;
  toml::table input;  // the input after --set overrides, for the resolved copy
  std::filesystem::path base_dir = ".";
};

// Parses the text of a case as TOML. Throws InputError for a syntax error (naming source, line and column)
// and for keys or values nested so deeply that parsing them could exhaust the stack.
toml::table parse_toml(std::string_view text, const std::string& source);

// Reads and validates a case file, applying overrides ("key.path=value") first.
CaseSpec load_case(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
// base_dir resolves relative paths in the case (mesh files).
CaseSpec parse_case(toml::table input, const std::filesystem::path& base_dir = ".");

// Applies one "a.b[0].c=value" override to a TOML table. The value is parsed as TOML; if it is not
// valid TOML it is taken as a string.
void apply_override(toml::table& table, const std::string& assignment);

// Particles a selection picks, in index order. Throws InputError if it picks none.
std::vector<Index> select(const Model& model, const Selection& s);

// Estimated number of particles of a case (from the bodies' box volumes), used to refuse models that
// cannot fit in memory before allocating them.
double estimated_particles(const CaseSpec& c);
double bytes_per_particle_estimate();

}  // namespace dlsm::io
