// Invariance: the same cases on 1 and 2 threads give bitwise the same histories and final state.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

// The same case on 1 and 2 threads: histories and final state identical to the last bit.
TEST(Invariance, ThreadCountDoesNotChangeResults) {
  struct Case {
    std::string file, extra;
  };
  const Case cases[] = {
      {"uniaxial/uniaxial.toml", "--set lattice.particle_size=1.0 --set output.history_every=10"},
      {"pwave/pwave.toml", "--set 'bodies[0].box.max=[1.0,1.0,6.0]' --set stages.0.duration=0.001"},
      {"jointed_block/jointed_block.toml", "--set lattice.particle_size=1.0 --set output.history_every=10"},
      // With the surface correction (issue 14): the corrected face bonds of a jointed block.
      {"jointed_block/jointed_block.toml",
       "--set lattice.particle_size=1.0 --set output.history_every=10 --set lattice.surface_correction=true"},
      {"jointed_block/jointed_block.toml",
       "--set lattice.particle_size=1.0 --set output.history_every=10 --set solver.kinematics=large"},
  };
  for (const auto& c : cases) {
    std::string hist[2], summ[2];
    for (int t : {1, 2}) {
      const auto dir = temp_dir("threads" + std::to_string(t));
      const auto r = run_dlsm("run " + example(c.file) + " -q --threads " + std::to_string(t) + " --out '" +
                                  dir.string() + "' " + c.extra,
                              dir / "log.txt");
      ASSERT_EQ(r.exit_code, 0) << r.output;
      hist[t - 1] = testing::read_file(dir / "history.csv");
      auto s = summary(dir);
      summ[t - 1] = s["monitors"].dump() + s["global"].dump() + s["steps"].dump();
      std::filesystem::remove_all(dir);
    }
    EXPECT_GT(hist[0].size(), 1000u);
    EXPECT_EQ(hist[0], hist[1]) << c.file;
    EXPECT_EQ(summ[0], summ[1]) << c.file;
  }
}

}  // namespace
}  // namespace dlsm
