// Parameter sweeps from one consolidated state: the case runs once up to the sweep stage and writes a
// checkpoint; every value of the parameter then resumes from that checkpoint (not from scratch). With
// a bracket, the critical value (the smallest stable one) is found by bisection. Under mpirun the values
// are shared between the ranks, one per rank at a time, and the bracket is cut into P + 1 parts per round.
//
// Realisations: a seed (`seed`, or a joint's `joints.N.dfn.seed`) changes the model, so each of its values
// builds its own model and runs its own first stage(s) (into base_<value dir>) before the sweep stage. The
// spread of the monitored results over the runs (mean, standard deviation, quantiles) is reported for any
// sweep.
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
  // Under mpirun: the ranks each value runs on (solver/domain.hpp); the P ranks form P / ranks_per_value
  // groups, each running one value at a time.
  int ranks_per_value = 1;
};

struct SweepRow {
  double value = 0;
  Vec3 u = Vec3::Zero();    // u_end - u_start of the monitor over the sweep stage
  double displacement = 0;  // |u_end - u_start| of the monitor over the sweep stage
  double velocity = 0;      // |v| of the monitor at the end
  bool stable = false;
  long long steps = 0;
  double wall_seconds = 0;
  std::string status;
  std::filesystem::path dir;
};

// The spread of a sample: mean, sample standard deviation (n - 1; 0 for one value), and quantiles by linear
// interpolation between order statistics (Hyndman & Fan type 7, numpy's default): q(p) = x[h] + (h - floor h)
// (x[h + 1] - x[h]), h = (n - 1) p on the sorted sample, 0-based.
struct Spread {
  std::size_t n = 0;
  double mean = 0, sd = 0, min = 0, q05 = 0, q25 = 0, median = 0, q75 = 0, q95 = 0, max = 0;
};
Spread spread_of(std::vector<double> sample);  // std::invalid_argument for an empty sample

// The sweep's quantities over its runs, in this order: displacement, velocity, ux, uy, uz.
struct SweepSpread {
  std::string quantity;
  Spread spread;
};
std::vector<SweepSpread> sweep_spread(const std::vector<SweepRow>& rows);

struct SweepResult {
  std::vector<SweepRow> rows;      // in the order run
  std::optional<double> critical;  // smallest stable value found by bisection
  std::optional<double> largest_unstable;
  int bisection_runs = 0;
  int bisection_rounds = 0;  // rounds of values run at once after the bracket's ends (one per run on 1 rank)
  int ranks = 1;             // MPI ranks the values were shared between (mpirun -np P)
  int ranks_per_value = 1;   // of them, the ranks that stepped one value's model together
  double base_wall_seconds = 0;  // the consolidation run
  double total_wall_seconds = 0;
};

// Runs the sweep; writes out_dir/base (the consolidation and its checkpoint), one directory per value,
// sweep.csv and sweep.json. Throws InputError for a bad parameter, monitor or bracket.
SweepResult run_sweep(const std::filesystem::path& case_file, const std::vector<std::string>& overrides,
                      const SweepOptions& options);

}  // namespace dlsm
