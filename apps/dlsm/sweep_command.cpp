// `dlsm sweep`: one stage value over several runs resumed from one consolidated checkpoint; bisection.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/run/sweep.hpp"

namespace dlsm::cli {

namespace {

struct SweepArgs {
  SweepOptions sw;
  std::string case_file, out_dir, values, bisect, criterion = "displacement";
  std::vector<std::string> overrides;
  bool no_plot = false;
};

void plot_sweep(const std::filesystem::path& dir) {
  const std::filesystem::path script = std::filesystem::path(DLSM_SCRIPTS_DIR) / "plot_sweep.py";
  if (!std::filesystem::exists(script) || !std::filesystem::exists("/usr/bin/python3")) {
    std::printf("plots: run /usr/bin/python3 scripts/plot_sweep.py %s\n", dir.c_str());
    return;
  }
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + dir.string() + "'";
  if (std::system(cmd.c_str()) != 0) log::warn("plotting failed: {}", cmd);
}

std::pair<double, double> parse_bracket(const std::string& text) {
  const auto c = text.find(':');
  if (c == std::string::npos) throw InputError(fmt::format("--bisect {}: expected LO:HI, e.g. 30:40", text));
  const auto lo = split_numbers(text.substr(0, c), "--bisect"),
             hi = split_numbers(text.substr(c + 1), "--bisect");
  if (lo.size() != 1 || hi.size() != 1)
    throw InputError(fmt::format("--bisect {}: expected LO:HI, e.g. 30:40", text));
  return {lo[0], hi[0]};
}

void print_result(const SweepResult& r, const SweepOptions& sw) {
  std::printf("\n%-12s %-14s %-14s %s\n", "value", "displacement", "velocity", "stable");
  auto rows = r.rows;
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.value < b.value; });
  for (const auto& row : rows)
    std::printf("%-12g %-14.4e %-14.4e %s\n", row.value, row.displacement, row.velocity,
                row.stable ? "yes" : "no");
  if (rows.size() > 1) {
    std::printf("\n%-13s %-11s %-11s %-11s %-11s %-11s %-11s\n", "over runs", "mean", "sd", "q05", "median",
                "q95", "max");
    for (const auto& [q, sp] : sweep_spread(r.rows))
      std::printf("%-13s %-11.4e %-11.4e %-11.4e %-11.4e %-11.4e %-11.4e\n", q.c_str(), sp.mean, sp.sd,
                  sp.q05, sp.median, sp.q95, sp.max);
  }
  if (r.critical)
    std::printf(
        "critical value (smallest stable): %g (largest unstable %g, tolerance %g) after %d bisection runs "
        "in %d rounds on %d rank%s%s\n",
        *r.critical, *r.largest_unstable, sw.tolerance, r.bisection_runs, r.bisection_rounds, r.ranks,
        r.ranks == 1 ? "" : "s",
        r.ranks_per_value > 1 ? fmt::format(" ({} per value)", r.ranks_per_value).c_str() : "");
  std::printf("consolidation %.1f s, total %.1f s for %zu runs; table in %s\n", r.base_wall_seconds,
              r.total_wall_seconds, r.rows.size(), (sw.out_dir / "sweep.csv").c_str());
}

int run(SweepArgs& a) {
  auto& sw = a.sw;
  sw.criterion =
      a.criterion == "velocity" ? SweepOptions::Criterion::kVelocity : SweepOptions::Criterion::kDisplacement;
  if (sw.stage > 0) sw.stage -= 1;
  if (!a.values.empty())
    for (const auto& v : split_numbers(a.values, "--values")) sw.values.push_back(v);
  if (!a.bisect.empty()) sw.bracket = parse_bracket(a.bisect);
  if (sw.values.empty() && !sw.bracket) throw InputError("sweep: give --values, --bisect, or both");
  sw.out_dir = a.out_dir.empty() ? std::filesystem::path("results") /
                                       (std::filesystem::path(a.case_file).stem().string() + "_sweep")
                                 : std::filesystem::path(a.out_dir);
  sw.report = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  log::set_level(log::Level::warn);
  const auto r = run_sweep(a.case_file, a.overrides, sw);
  if (ranks::rank() != 0) return kOk;  // rank 0 prints the table and draws the plot
  print_result(r, sw);
  if (!a.no_plot) plot_sweep(sw.out_dir);
  return kOk;
}

}  // namespace

Command add_sweep(CLI::App& parent, CommonOptions& common) {
  auto a = std::make_shared<SweepArgs>();
  auto* sweep =
      parent.add_subcommand("sweep",
                            "Run the last stage of a case for several values of one of its keys, each "
                            "resumed from the same consolidated checkpoint; bisect for the critical value");
  sweep->add_option("case", a->case_file, "case file (TOML)")->required();
  sweep
      ->add_option(
          "--parameter,-p", a->sw.parameter,
          "key of the sweep stage, e.g. stages.1.joints.A.friction, or a seed (seed, joints.N.dfn.seed)")
      ->required();
  sweep->add_option("--values", a->values, "comma-separated values to run, e.g. 30,32,34");
  sweep->add_option("--bisect", a->bisect, "LO:HI bracket (LO unstable, HI stable) for the critical value");
  sweep->add_option("--tolerance", a->sw.tolerance, "bisection tolerance (default 0.1)");
  sweep->add_option("--monitor", a->sw.monitor, "monitor judged for stability")->required();
  sweep
      ->add_option("--criterion", a->criterion,
                   "displacement (of the monitor during the sweep stage) or velocity (at its end)")
      ->check(CLI::IsMember({"displacement", "velocity"}));
  sweep->add_option("--threshold", a->sw.threshold, "stable when the criterion is below this (m or m/s)")
      ->required();
  sweep->add_option("--stage", a->sw.stage, "the sweep stage, 1-based (default: the last)")
      ->check(positive_integer());
  sweep->add_option("--out,-o", a->out_dir, "output directory (default: results/<case name>_sweep)")
      ->check(non_empty());
  sweep->add_option("--set,-s", a->overrides, "override a case value for every run")->take_all();
  sweep->add_option("--threads,-j", common.threads, "OpenMP threads")->check(non_negative_integer());
  sweep
      ->add_option(
          "--ranks-per-value", a->sw.ranks_per_value,
          "under mpirun: MPI ranks that step one value's model together (default 1: a value per rank)")
      ->check(positive_integer());
  sweep->add_flag("--no-plot", a->no_plot, "do not call scripts/plot_sweep.py");
  return {sweep, [a] { return run(*a); }};
}

}  // namespace dlsm::cli
