// Parameter sweeps from one consolidated state: the case runs once up to the sweep stage and writes a
// checkpoint; every value of the parameter then resumes from that checkpoint (not from scratch). With
// a bracket, the critical value (the smallest stable one) is found by bisection.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dlsm/run/runner.hpp"

namespace dlsm {

struct SweepOptions {
  std::string parameter;       // a case key of the sweep stage, e.g. stages.1.joints.A.friction
  std::vector<double> values;  // values to run (may be empty when bisecting)
  std::optional<std::pair<double, double>> bracket;  // bisection interval (lo unstable, hi stable)
  double tolerance = 0.1;                            // bisection stops when hi - lo <= tolerance
  std::string monitor;                               // the monitor judged
  enum class Criterion { kDisplacement, kVelocity } criterion = Criterion::kDisplacement;
  double threshold = 0;  // stable when the criterion's value is below it
  int stage = -1;        // the sweep stage (0-based); -1: the last stage
  std::filesystem::path out_dir = "results/sweep";
  std::function<void(const std::string&)> report;  // one line per finished run
};

struct SweepRow {
  double value = 0;
  double displacement = 0;  // |u_end - u_start| of the monitor over the sweep stage
  double velocity = 0;      // |v| of the monitor at the end
  bool stable = false;
  long long steps = 0;
  double wall_seconds = 0;
  std::string status;
  std::filesystem::path dir;
};

struct SweepResult {
  std::vector<SweepRow> rows;      // in the order run
  std::optional<double> critical;  // smallest stable value found by bisection
  std::optional<double> largest_unstable;
  int bisection_runs = 0;
  double base_wall_seconds = 0;  // the consolidation run
  double total_wall_seconds = 0;
};

// Runs the sweep; writes out_dir/base (the consolidation and its checkpoint), one directory per value,
// sweep.csv and sweep.json. Throws InputError for a bad parameter, monitor or bracket.
SweepResult run_sweep(const std::filesystem::path& case_file, const std::vector<std::string>& overrides,
                      const SweepOptions& options);

}  // namespace dlsm
