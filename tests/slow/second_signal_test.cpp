// The second-signal exit of a running dlsm (README "Ctrl-C or SIGTERM"): a first SIGINT asks the run to stop
// after its current step (with a checkpoint); a second one more than 3 s later aborts at once, outside a
// write, with exit code 130. A run stops within a step, so the probe needs a phase longer than 3 s that is
// not a step: the model build of a 1.7 million particle block (about 7 s; 640 MB), during which both signals
// arrive. The aborted run leaves no checkpoint and no summary, and exits well before the build would end.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;
namespace fs = std::filesystem;

const char* kBigBlock = R"([lattice]
particle_size = 0.01
[materials.rock]
E = 1.0e9
nu = 0.2
density = 2500.0
[[bodies]]
name = "cube"
material = "rock"
box = { min = [0.0, 0.0, 0.0], max = [1.2, 1.2, 1.2] }
[output]
vtk = false
[[stages]]
name = "s"
steps = 10
)";

TEST(SecondSignal, ALaterSignalAbortsTheRunAtOnce) {
  const auto dir = temp_dir("second_signal");
  const std::string file = write_case(dir, "big.toml", kBigBlock);
  const auto out = dir / "o";
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const pid_t pid = spawn_dlsm({"run", file, "-q", "--threads", "1", "--out", out.string()}, dir / "log");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(::kill(pid, SIGINT), 0);  // the first: stop after the current step
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));
  int status = 0;
  if (waitpid(pid, &status, WNOHANG) == pid)
    GTEST_SKIP() << "the model was built and the run stopped before the second signal (a fast machine): "
                 << read_file(dir / "log");
  const auto t_second = clock::now();
  ASSERT_EQ(::kill(pid, SIGINT), 0);  // more than 3 s later: abort
  const int code = wait_dlsm(pid);
  const double after = std::chrono::duration<double>(clock::now() - t_second).count();
  const double total = std::chrono::duration<double>(clock::now() - t0).count();
  std::printf("second signal: exit %d, %.3f s after it (%.2f s in all)\n", code, after, total);
  EXPECT_EQ(code, 130) << read_file(dir / "log");
  // At once: no step, no checkpoint, no summary (the build alone takes about 7 s).
  EXPECT_LT(after, 1.0);
  EXPECT_FALSE(fs::exists(out / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
