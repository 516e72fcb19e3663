// dlsm command-line program: run or check a case file, or run the built-in benchmark.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/io/case.hpp"
#include "dlsm/run/bench.hpp"
#include "dlsm/run/runner.hpp"

namespace {

enum Exit { kOk = 0, kInputError = 2, kUnstable = 3, kRuntimeError = 4, kInterrupted = 130 };

std::string hms(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--:--";
  const long t = static_cast<long>(s + 0.5);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}

// A progress bar with ETA on a terminal; plain lines every ~10 s otherwise (logs, CI).
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : tty_(isatty(fileno(stderr)) != 0), quiet_(quiet) {}

  void operator()(const dlsm::ProgressInfo& p) {
    if (quiet_) return;
    std::string what;
    double frac = -1;
    if (p.stage_steps_planned > 0) {
      frac = double(p.stage_step) / double(p.stage_steps_planned);
      what = fmt::format("step {}/{}", p.stage_step, p.stage_steps_planned);
    } else {
      what = fmt::format("step {} ratio {:.2e} -> {:.1e}", p.stage_step, p.ratio, p.target_ratio);
      if (p.ratio > 0 && p.target_ratio > 0 && p.ratio < 1)
        frac = std::min(1.0, std::log(p.ratio) / std::log(p.target_ratio));
    }
    if (p.stage_index != stage_) {
      stage_ = p.stage_index;
      stage_start_ = p.elapsed_seconds;
    }
    const double stage_elapsed = p.elapsed_seconds - stage_start_;
    const double eta = frac > 0.01 ? stage_elapsed * (1 - frac) / frac : -1;
    const std::string head = fmt::format("[{}/{}] {}", p.stage_index + 1, p.stage_count, p.stage);
    if (tty_) {
      const int width = 30;
      const int filled = frac >= 0 ? static_cast<int>(frac * width + 0.5) : 0;
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.resize(width, frac >= 0 ? '.' : '?');
      std::fprintf(stderr, "\r%s [%s] %3.0f%% %s t=%.4gs ETA %s   ", head.c_str(), bar.c_str(),
                   frac >= 0 ? 100 * frac : 0.0, what.c_str(), p.time, hms(eta).c_str());
      if (p.stage_done) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    } else if (p.stage_done || p.elapsed_seconds - last_line_ >= 10.0) {
      last_line_ = p.elapsed_seconds;
      std::fprintf(stderr, "%s %s t=%.6gs elapsed %s ETA %s%s\n", head.c_str(), what.c_str(), p.time,
                   hms(p.elapsed_seconds).c_str(), hms(eta).c_str(), p.stage_done ? " (stage done)" : "");
    }
  }

 private:
  bool tty_, quiet_;
  int stage_ = -1;
  double stage_start_ = 0, last_line_ = 0;
};

std::atomic<bool> g_stop{false};

// First SIGINT/SIGTERM: finish the step, checkpoint, flush, exit. Second: exit at once.
extern "C" void on_signal(int) {
  if (g_stop.exchange(true)) std::_Exit(kInterrupted);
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
void parse_checkpoint_every(const std::string& text, dlsm::RunOptions& opt) {
  if (text.empty()) return;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  const std::string unit = end ? std::string(end) : "";
  if (!(v > 0) || !std::isfinite(v) || (unit != "" && unit != "s"))
    throw dlsm::InputError(fmt::format("--checkpoint-every {}: expected a positive number of steps (e.g. 1000) or of "
                                       "simulated seconds (e.g. 0.5s)", text));
  if (unit == "s") {
    opt.checkpoint_every_time = v;
  } else {
    if (std::floor(v) != v) throw dlsm::InputError(fmt::format("--checkpoint-every {}: a step count must be an integer", text));
    opt.checkpoint_every_steps = static_cast<long long>(v);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dlsm: Distinct Lattice Spring Model for jointed rock masses"};
  app.require_subcommand(1);
  std::string case_file, out_dir;
  std::vector<std::string> overrides;
  int threads = 0;
  bool quiet = false;

  std::string checkpoint_every, resume;
  long long stop_after = 0;
  auto* run = app.add_subcommand("run", "Run a case file, or resume a run from a checkpoint");
  run->add_option("case", case_file, "case file (TOML)");
  run->add_option("--checkpoint-every", checkpoint_every,
                  "write DIR/checkpoint.h5 every N steps (e.g. 1000) or every T simulated seconds (e.g. 0.5s)");
  run->add_option("--resume", resume, "continue the run saved in this checkpoint (its case and values are used)");
  run->add_option("--stop-after", stop_after, "stop after this many steps of the run, writing a checkpoint")
      ->check(CLI::PositiveNumber);
  run->add_option("--out,-o", out_dir, "output directory (default: results/<case name>)");
  run->add_option("--set,-s", overrides, "override a case value, e.g. --set materials.rock.E=2e9")->take_all();
  run->add_option("--threads,-j", threads, "OpenMP threads (default: all cores)")->check(CLI::NonNegativeNumber);
  run->add_flag("--quiet,-q", quiet, "no progress output");

  auto* check = app.add_subcommand("check", "Validate a case file and build its model without running it");
  check->add_option("case", case_file, "case file (TOML)")->required();
  check->add_option("--set,-s", overrides, "override a case value")->take_all();

  dlsm::bench::BenchOptions bench_opt;
  std::string bench_json;
  auto* bench = app.add_subcommand("bench", "Time the full step on a cubic II block of n^3 particles (no case file)");
  bench->add_option("--n", bench_opt.n, "particles per side (n^3 particles)")->capture_default_str();
  bench->add_option("--steps", bench_opt.steps, "timed steps (after one warm-up step)")->capture_default_str();
  bench->add_option("--threads", bench_opt.threads, "thread counts to run, e.g. 1,2")->capture_default_str()->delimiter(',');
  bench->add_option("--joints", bench_opt.joint_spacing,
                    "cut the block by a Mohr-Coulomb joint set (dip 60, dip direction 30) of this spacing, m");
  bench->add_option("--repeat", bench_opt.repeat, "timed runs per thread count; the best is reported")->capture_default_str();
  bench->add_option("--json", bench_json, "also write the results to this file (JSON array, one record per thread count)");

  CLI11_PARSE(app, argc, argv);
  if (threads > 0) omp_set_num_threads(threads);

  try {
    if (bench->parsed()) {
      const auto records = dlsm::bench::run_bench(bench_opt);
      std::fputs(dlsm::bench::format_report(records).c_str(), stdout);
      if (!bench_json.empty()) dlsm::bench::write_json(bench_json, records);
      return kOk;
    }
    dlsm::RunOptions opt;
    dlsm::io::CaseSpec spec;
    if (run->parsed() && !resume.empty()) {
      if (!case_file.empty() || !overrides.empty())
        throw dlsm::InputError("--resume: the case and its values come from the checkpoint; give no case file or --set");
      const auto header = dlsm::io::read_checkpoint_header(resume);
      toml::table input;
      try {
        input = toml::parse(header.case_text);
      } catch (const toml::parse_error& e) {
        throw dlsm::InputError(fmt::format("checkpoint '{}' holds an unreadable case: {}", resume, e.description()));
      }
      spec = dlsm::io::parse_case(std::move(input), header.base_dir);
      opt.resume = resume;
      if (out_dir.empty()) out_dir = std::filesystem::path(resume).parent_path().string();
      if (out_dir.empty()) out_dir = ".";
    } else {
      if (case_file.empty()) throw dlsm::InputError("run: expected a case file (or --resume CHECKPOINT)");
      spec = dlsm::io::load_case(case_file, overrides);
    }
    if (check->parsed()) {
      const auto model = dlsm::build_case_model(spec);
      dlsm::validate_selections(model, spec);
      std::printf("%s: OK (%d particles, %zu continuum bonds, %zu stages)\n", case_file.c_str(), model.particles.size(),
                  model.bonds.size(), spec.stages.size());
      return kOk;
    }
    parse_checkpoint_every(checkpoint_every, opt);
    opt.stop_after_steps = stop_after;
    install_signal_handlers();
    opt.stop = &g_stop;
    opt.out_dir = out_dir.empty() ? std::filesystem::path("results") / std::filesystem::path(case_file).stem()
                                  : std::filesystem::path(out_dir);
    ProgressPrinter printer(quiet);
    opt.progress = [&](const dlsm::ProgressInfo& p) { printer(p); };
    const auto r = dlsm::run_case(spec, opt);
    if (r.status == "unstable") {
      dlsm::log::error("{}", r.message);
      return kUnstable;
    }
    if (r.status == "interrupted") {
      dlsm::log::error("{}", r.message);
      return kInterrupted;
    }
    if (r.status == "stopped") {
      std::printf("%s\n", r.message.c_str());
      return kOk;
    }
    std::printf("completed %lld steps (t = %.6g s); results in %s\n", r.steps, r.time, opt.out_dir.c_str());
    return kOk;
  } catch (const dlsm::InputError& e) {
    dlsm::log::error("{}", e.what());
    return kInputError;
  } catch (const std::exception& e) {
    dlsm::log::error("{}", e.what());
    return kRuntimeError;
  }
}
