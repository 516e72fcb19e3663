// dlsm command-line program: one subcommand per task (run, check, sweep, wedge, bench, docs); each lives in
// its own file (*_command.cpp). This file parses the command line and maps errors to exit codes.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "cli.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/run/docs.hpp"

namespace dlsm::cli {

Command add_docs(CLI::App& parent) {
  auto* d =
      parent.add_subcommand("docs", "Print the generated key reference of docs/CASE_FILE.md (markdown)");
  return {d, [] {
            std::fputs(case_file_reference().c_str(), stdout);
            return int{kOk};
          }};
}

}  // namespace dlsm::cli

namespace {

using namespace dlsm::cli;

// A usage error: a short message and the help hint on stderr, exit code 2. Help and --version exit 0.
int usage_error(const CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0) return dlsm::ranks::rank() == 0 ? app.exit(e) : 0;
  if (dlsm::ranks::rank() > 0) return kInputError;  // every rank parses the same line: rank 0 says it
  std::fprintf(stderr, "error: %s\nrun 'dlsm --help' (or 'dlsm COMMAND --help') for the options\n", e.what());
  return kInputError;
}

}  // namespace

// MPI for the whole of main(): started first, finished on every way out.
struct RanksGuard {
  RanksGuard(int& argc, char**& argv) { dlsm::ranks::start(argc, argv); }
  ~RanksGuard() { dlsm::ranks::finish(); }
  RanksGuard(const RanksGuard&) = delete;
  RanksGuard& operator=(const RanksGuard&) = delete;
};

// An error this rank alone has seen ends every rank (the others would wait for it in their next
// collective); an error all ranks share (ranks::collective) is reported once, by rank 0, and every rank
// exits with its code.
int fail(int code) {
  if (dlsm::ranks::size() > 1 && !dlsm::ranks::error_is_shared()) dlsm::ranks::abort_all(code);
  return code;
}

int main(int argc, char** argv) {
  RanksGuard ranks(argc, argv);
  // Under mpirun only rank 0 speaks: progress, logs, warnings and errors are printed once.
  if (dlsm::ranks::rank() > 0) dlsm::log::set_sink([](dlsm::log::Level, std::string_view) {});
  // Blocks of 1 MB and more are mapped, so the build's and the outputs' large temporaries go back to the
  // system when freed (glibc's default threshold grows to 32 MB and keeps such blocks resident).
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  CLI::App app{"dlsm: Distinct Lattice Spring Model for jointed rock masses"};
  app.require_subcommand(1);
  app.set_version_flag("--version", []() -> std::string {
    try {
      dlsm::init_kernels();
    } catch (const dlsm::InputError& e) {
      return fmt::format("dlsm {}\nerror: {}", DLSM_VERSION, e.what());
    }
    return fmt::format(
        "dlsm {}\nkernel: {} (compiled: {}; this CPU runs: {}; DLSM_KERNEL=NAME forces one)\nmpi: {}",
        DLSM_VERSION, dlsm::kernel_name(), fmt::join(dlsm::compiled_kernels(), ", "),
        fmt::join(dlsm::supported_kernels(), ", "),
        dlsm::ranks::built_with_mpi()
            ? "yes (mpirun -np P dlsm run|bench steps one model on P ranks; dlsm sweep runs P values at once)"
            : "no");
  });
  CommonOptions common;
  const Command commands[] = {add_run(app, common), add_check(app), add_sweep(app, common),
                              add_wedge(app),       add_bench(app), add_docs(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return usage_error(app, e);
  }
  if (common.quiet) dlsm::log::set_level(dlsm::log::Level::warn);
  try {
    dlsm::init_kernels();  // a bad DLSM_KERNEL stops here, before anything runs
    apply_threads(common.threads);
    for (const auto& c : commands) {
      if (!c.app->parsed()) continue;
      // Under mpirun: a sweep runs its values on the ranks; run and bench step one model on all of them
      // (solver/domain.hpp). The other commands are one-process tools. The same answer on every rank.
      dlsm::ranks::collective([&] {
        const std::string name = c.app->get_name();
        if (dlsm::ranks::size() > 1 && name != "sweep" && name != "run" && name != "bench")
          throw dlsm::InputError(
              fmt::format("dlsm {} on {} MPI ranks: only run, bench and sweep use several ranks; run it "
                          "without mpirun",
                          name, dlsm::ranks::size()));
      });
      return c.run();
    }
    return kInputError;  // require_subcommand(1) makes this unreachable
  } catch (const dlsm::InputError& e) {
    dlsm::log::error("{}", e.what());
    return fail(kInputError);
  } catch (const std::exception& e) {
    dlsm::log::error("{}", e.what());
    return fail(kRuntimeError);
  }
}
