// `dlsm bench`: the step benchmark on an n^3 block (docs/PERFORMANCE.md).
#include <cstdio>
#include <memory>

#include "cli.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/run/bench.hpp"

namespace dlsm::cli {

Command add_bench(CLI::App& parent) {
  struct Args {
    bench::BenchOptions opt;
    std::string json;
  };
  auto a = std::make_shared<Args>();
  auto* b = parent.add_subcommand("bench",
                                  "Time the full step on a cubic II block of n^3 particles (no case file)");
  b->add_option("--n", a->opt.n, "particles per side (n^3 particles)")
      ->capture_default_str()
      ->check(positive_integer());
  b->add_option("--steps", a->opt.steps, "timed steps (after one warm-up step)")
      ->capture_default_str()
      ->check(positive_integer());
  b->add_option("--threads", a->opt.threads, "thread counts to run, e.g. 1,2")
      ->capture_default_str()
      ->delimiter(',')
      ->check(positive_integer());
  b->add_option("--joints", a->opt.joint_spacing,
                "cut the block by a Mohr-Coulomb joint set (dip 60, dip direction 30) of this spacing, m");
  b->add_option("--repeat", a->opt.repeat, "timed runs per thread count; the best is reported")
      ->capture_default_str()
      ->check(positive_integer());
  b->add_option(
      "--kernel", a->opt.kernel,
      "run this kernel (baseline, sse4, avx2, avx512: see dlsm --version); default: the best this CPU runs, "
      "or DLSM_KERNEL");
  b->add_option("--kinematics", a->opt.kinematics,
                "solver.kinematics: small (the paper's linearised springs) or large (rotations of any size)")
      ->capture_default_str();
  b->add_flag("--contacts", a->opt.contacts,
              "also detect new contacts ([contact] defaults; needs --kinematics large): on the intact block "
              "there are none to find, so this times the detection");
  b->add_flag("--surface-correction", a->opt.surface_correction,
              "lattice.surface_correction = true: the block's face bonds get their own laws (issue 14)");
  b->add_option("--json", a->json,
                "also write the results to this file (JSON array, one record per thread count)")
      ->check(non_empty());
  return {b, [a] {
            const auto records = bench::run_bench(a->opt);
            if (ranks::rank() != 0) return int{kOk};  // rank 0 reports the run of all ranks
            std::fputs(bench::format_report(records).c_str(), stdout);
            if (!a->json.empty()) bench::write_json(a->json, records);
            return int{kOk};
          }};
}

}  // namespace dlsm::cli
