// `dlsm run` and `dlsm check`.
#include <fmt/format.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/interrupt.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/io/case.hpp"
#include "dlsm/run/check.hpp"
#include "dlsm/run/runner.hpp"
#include "progress.hpp"

namespace dlsm::cli {

namespace {

// SIGINT/SIGTERM: the first stops the run after its step (checkpoint, flushed outputs, exit 130); copies
// within the grace period (group signals) are ignored; a later one aborts, after any write in progress
// (core/interrupt.hpp).
extern "C" void on_signal(int) {
  interrupt::on_signal(kInterrupted);
}

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // A file-size limit must make writes fail (a clear error), not kill the process.
  std::signal(SIGXFSZ, SIG_IGN);
}

// "1000" -> every 1000 steps; "0.5s" -> every 0.5 s of simulated time.
void parse_checkpoint_every(const std::string& text, RunOptions& opt) {
  if (text.empty()) return;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  const std::string unit = end ? std::string(end) : "";
  if (!(v > 0) || !std::isfinite(v) || (unit != "" && unit != "s"))
    throw InputError(
        fmt::format("--checkpoint-every {}: expected a positive number of steps (e.g. 1000) or of "
                    "simulated seconds (e.g. 0.5s)",
                    text));
  if (unit == "s") {
    opt.checkpoint_every_time = v;
  } else {
    if (std::floor(v) != v)
      throw InputError(fmt::format("--checkpoint-every {}: a step count must be an integer", text));
    opt.checkpoint_every_steps = static_cast<long long>(v);
  }
}

struct RunArgs {
  std::string case_file, out_dir, checkpoint_every, resume;
  std::vector<std::string> overrides;
  long long stop_after = 0;
  bool force = false;
};

// The case of a run: the case file with overrides, or the checkpoint's case for --resume.
io::CaseSpec run_case_spec(const RunArgs& a, RunOptions& opt, std::string& out_dir) {
  if (a.resume.empty()) {
    if (a.case_file.empty()) throw InputError("run: expected a case file (or --resume CHECKPOINT)");
    return io::load_case(a.case_file, a.overrides);
  }
  if (!a.case_file.empty())
    throw InputError(
        "--resume: the case comes from the checkpoint; give no case file (--set may change later stages and "
        "outputs)");
  const auto header = io::read_checkpoint_header(a.resume);
  opt.resume = a.resume;
  if (out_dir.empty()) out_dir = std::filesystem::path(a.resume).parent_path().string();
  if (out_dir.empty()) out_dir = ".";
  return resume_case(header, a.overrides, a.resume);
}

int run(const RunArgs& a, const CommonOptions& common) {
  // First: a signal while the case or checkpoint is read (seconds for a large one) stops the run after its
  // first step, with a checkpoint, instead of killing it.
  install_signal_handlers();
  RunOptions opt;
  std::string out_dir = a.out_dir;
  const io::CaseSpec spec = run_case_spec(a, opt, out_dir);
  parse_checkpoint_every(a.checkpoint_every, opt);
  opt.stop_after_steps = a.stop_after;
  opt.replace_outputs = a.force;
  opt.stop = &interrupt::stop_flag();
  opt.out_dir = out_dir.empty() ? std::filesystem::path("results") / std::filesystem::path(a.case_file).stem()
                                : std::filesystem::path(out_dir);
  ProgressPrinter printer(common.quiet);
  if (ranks::rank() == 0) opt.progress = [&](const ProgressInfo& p) { printer(p); };
  // Under mpirun every rank steps its share of the one model (solver/domain.hpp); rank 0 writes and prints.
  opt.distributed = ranks::size() > 1;
  std::unique_ptr<Run> run_of_case;
  ranks::collective([&] { run_of_case = std::make_unique<Run>(spec, opt); });  // bad input: on every rank
  const auto r = run_of_case->execute();
  if (ranks::rank() != 0) {  // the same status, so the same exit code, as rank 0's
    switch (r.status) {
      case RunStatus::kUnstable:
        return kUnstable;
      case RunStatus::kInterrupted:
        return kInterrupted;
      default:
        return kOk;
    }
  }
  switch (r.status) {
    case RunStatus::kUnstable:
      log::error("{}", r.message);
      return kUnstable;
    case RunStatus::kInterrupted:
      log::error("{}", r.message);
      return kInterrupted;
    case RunStatus::kStopped:
      std::printf("%s\n", r.message.c_str());
      return kOk;
    case RunStatus::kCompleted:
      break;
  }
  std::printf("completed %lld steps (t = %.6g s); results in %s\n", r.steps, r.time, opt.out_dir.c_str());
  if (r.contacts && !common.quiet) {
    const double wall = r.wall_seconds > 0 ? r.wall_seconds : 1.0;
    std::printf(
        "contacts: %llu list builds (%llu after bond releases), %.3g s (%.1f %% of the run's %.4g s, %.3g s "
        "per build); rebuild tests %.3g s (%.1f %%); contact forces %.3g s (%.1f %%)\n",
        r.contact_builds, r.contact_builds_on_release, r.contact_build_seconds,
        100 * r.contact_build_seconds / wall, r.wall_seconds,
        r.contact_builds ? r.contact_build_seconds / static_cast<double>(r.contact_builds) : 0.0,
        r.contact_check_seconds, 100 * r.contact_check_seconds / wall, r.contact_force_seconds,
        100 * r.contact_force_seconds / wall);
  }
  return kOk;
}

}  // namespace

Command add_run(CLI::App& parent, CommonOptions& common) {
  auto a = std::make_shared<RunArgs>();
  auto* run_app = parent.add_subcommand("run", "Run a case file, or resume a run from a checkpoint");
  run_app->add_option("case", a->case_file, "case file (TOML)");
  run_app->add_option(
      "--checkpoint-every", a->checkpoint_every,
      "write DIR/checkpoint.h5 every N steps (e.g. 1000) or every T simulated seconds (e.g. 0.5s)");
  run_app
      ->add_option("--resume", a->resume,
                   "continue the run saved in this checkpoint (its case and values are used)")
      ->check(non_empty());
  run_app
      ->add_option("--stop-after", a->stop_after,
                   "stop after this many steps of the run, writing a checkpoint")
      ->check(positive_integer());
  run_app->add_option("--out,-o", a->out_dir, "output directory (default: results/<case name>)")
      ->check(non_empty());
  run_app->add_option("--set,-s", a->overrides, "override a case value, e.g. --set materials.rock.E=2e9")
      ->take_all();
  run_app->add_flag("--force,-f", a->force, "replace the results of another run in the output directory");
  run_app->add_option("--threads,-j", common.threads, "OpenMP threads (default: all cores)")
      ->check(non_negative_integer());
  run_app->add_flag("--quiet,-q", common.quiet,
                    "no progress and no informational messages (warnings and errors stay)");
  return {run_app, [a, &common] { return run(*a, common); }};
}

Command add_check(CLI::App& parent) {
  auto a = std::make_shared<RunArgs>();
  auto* check = parent.add_subcommand("check", "Validate a case file and build its model without running it");
  check->add_option("case", a->case_file, "case file (TOML)")->required();
  check->add_option("--set,-s", a->overrides, "override a case value")->take_all();
  return {check, [a] {
            const auto spec = io::load_case(a->case_file, a->overrides);
            const auto report = check_case(spec);
            const auto& d = report.derived;
            std::printf("%s: OK (%lld particles, %lld continuum bonds, %zu stages)\n\n%s",
                        a->case_file.c_str(), static_cast<long long>(d["particles"].value_or(0)),
                        static_cast<long long>(d["continuum_bonds"].value_or(0)), spec.stages.size(),
                        format_check_report(report).c_str());
            return int{kOk};
          }};
}

}  // namespace dlsm::cli
