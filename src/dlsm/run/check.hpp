// `dlsm check`: everything a run does before its first step (build the model, resolve every selection,
// choose the time step), so that it fails wherever `dlsm run` would, and the values a user checks before a
// long run: the derived values of resolved.toml, and per stage its steps and an estimate of its wall time.
#pragma once

#include <toml++/toml.h>

#include <string>
#include <vector>

#include "dlsm/io/case.hpp"

namespace dlsm {

struct StageEstimate {
  std::string name;
  std::string end;          // "steps", "duration", or "until_ratio" (then `steps` is the limit)
  long long steps = 0;      // planned, or the most an until_ratio stage may take
  double simulated = 0;     // s of simulated time of those steps
  double wall_seconds = 0;  // steps x the measured cost of a step on this machine
};

struct CheckReport {
  toml::table derived;  // as [derived] of resolved.toml
  double dt = 0;
  double seconds_per_step = 0;  // measured on the model (a few steps after a warm-up)
  int measured_steps = 0;
  std::vector<StageEstimate> stages;
  std::vector<std::string> resolution;  // resolution_warnings, also logged as warnings
};

// The bending error of a cantilever against Timoshenko beam theory, as measured (docs/VERIFICATION.md,
// "Bending", scripts/bending_table.py), and the particle count through a thickness below which it exceeds
// kBendingTolerance, with the surface correction (corrected = true) or without.
inline constexpr double kBendingTolerance = 0.10;
double particles_for_bending(bool corrected);

// Warnings about thin parts of the model (issue 14): a body thinner than particles_for_bending() particles
// along an axis, and a joint set whose spacing is below that many particle sizes (the columns between its
// joints: their faces are joints, which the surface correction leaves alone, so the plain figure applies);
// each says what lattice.particle_size would meet it.
std::vector<std::string> resolution_warnings(const Model& model, const io::CaseSpec& c);

// Throws InputError as run_case would before its first step.
CheckReport check_case(const io::CaseSpec& c);

// The report as text for the terminal.
std::string format_check_report(const CheckReport& r);

}  // namespace dlsm
