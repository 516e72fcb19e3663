// Regression and verification runs of the dlsm program on the bundled examples.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "cli_support.hpp"

namespace dlsm {
namespace {

using testing::example;
using testing::run_dlsm;
using testing::summary;
using testing::temp_dir;

std::string fmt_args(double nu, const std::filesystem::path& dir) {
  std::ostringstream os;
  os << "run " << example("uniaxial/uniaxial.toml") << " -q --threads 2 --out '" << dir.string()
     << "' --set materials.rock.nu=" << nu << " --set output.vtk=false";
  return os.str();
}

// Uniaxial compression (examples/uniaxial): E from the top displacement over the effective length
// L - d (Eq. 44), nu from the lateral expansion over W - d. The example uses d = 0.25 m
// (40 x 40 x 80 particles); the lattice's free faces are softer than its bulk, an error of about
// 0.67/n (n particles across), 1.6-1.9 % at n = 40, so 2 % on E is a real bound, not a loose one.
TEST(ExampleUniaxial, RecoversYoungsModulusAndPoissonsRatio) {
  const double L = 20.0, W = 10.0, d = 0.25, p = 1e6, E = 1e9;
  for (double nu : {0.1, 0.2, 0.25}) {
    const auto dir = temp_dir("uniaxial");
    const auto r = run_dlsm(fmt_args(nu, dir), dir / "log.txt");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto s = summary(dir);
    const auto& m = s["monitors"];
    const double ez = (m["top"]["uz"].get<double>() - m["bottom"]["uz"].get<double>()) / (L - d);
    const double ex = (m["east"]["ux"].get<double>() - m["west"]["ux"].get<double>()) / (W - d);
    const double ey = (m["north"]["uy"].get<double>() - m["south"]["uy"].get<double>()) / (W - d);
    const double E_measured = -p / ez;
    const double nu_x = -ex / ez, nu_y = -ey / ez;
    std::printf("uniaxial nu=%.2f: E error %+.4f, nu error %+.4f / %+.4f, %d steps\n", nu, E_measured / E - 1,
                nu_x / nu - 1, nu_y / nu - 1, s["steps"].get<int>());
    EXPECT_NEAR(E_measured / E, 1.0, 0.02) << "nu = " << nu;
    EXPECT_NEAR(nu_x / nu, 1.0, 0.03) << "nu = " << nu;
    EXPECT_NEAR(nu_y / nu, 1.0, 0.03) << "nu = " << nu;
    std::filesystem::remove_all(dir);
  }
}

}  // namespace
}  // namespace dlsm

namespace dlsm {
namespace {

using testing::Csv;
using testing::read_csv;

// Time at which column `name` first reaches `level`, linearly interpolated between history rows.
double crossing_time(const Csv& h, const std::string& name, double level) {
  const auto t = h.col("time"), u = h.col(name);
  for (std::size_t k = 1; k < h.rows(); ++k)
    if (h.values[k][u] >= level) {
      const double a = h.values[k - 1][u], b = h.values[k][u];
      return h.values[k - 1][t] + (level - a) / (b - a) * (h.values[k][t] - h.values[k - 1][t]);
    }
  return NAN;
}

TEST(ExamplePWave, PulseTravelsAtPWaveSpeed) {
  const auto dir = temp_dir("pwave");
  const auto r = run_dlsm(
      "run " + example("pwave/pwave.toml") + " -q --threads 2 --out '" + dir.string() + "'", dir / "log.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Analytic speed from the resolved input's material values.
  const auto input = toml::parse_file((dir / "resolved.toml").string());
  const double E = input["materials"]["rock"]["E"].value<double>().value();
  const double nu = input["materials"]["rock"]["nu"].value<double>().value();
  const double rho = input["materials"]["rock"]["density"].value<double>().value();
  const double cp = std::sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho));
  // A sin^2 velocity pulse of peak v0 and length T displaces the face by v0 T / 2; the front's arrival is
  // when a monitor has moved half of that.
  const auto* fix = input["stages"][0]["fix"].as_array()->get(1)->as_table();
  const double v0 = (*fix)["velocity"][2].value<double>().value();
  const double T = (*fix)["time_function"]["duration"].value<double>().value();
  const Csv h = read_csv(dir / "history.csv");
  const double ta = crossing_time(h, "near.uz", 0.25 * v0 * T),
               tb = crossing_time(h, "far.uz", 0.25 * v0 * T);
  const auto s = summary(dir);
  const double za = s["monitors"]["near"]["position"][2], zb = s["monitors"]["far"]["position"][2];
  const double c = (zb - za) / (tb - ta);
  std::printf("P-wave: analytic %.1f m/s, measured %.1f m/s, error %+.4f\n", cp, c, c / cp - 1);
  EXPECT_NEAR(c / cp, 1.0, 0.03);
  std::filesystem::remove_all(dir);
}

// The same case on 1 and 2 threads: histories and final state identical to the last bit.
TEST(Invariance, ThreadCountDoesNotChangeResults) {
  struct Case {
    std::string file, extra;
  };
  const Case cases[] = {
      {"uniaxial/uniaxial.toml", "--set lattice.particle_size=1.0 --set output.history_every=10"},
      {"pwave/pwave.toml", "--set 'bodies[0].box.max=[1.0,1.0,6.0]' --set stages.0.duration=0.001"},
      {"jointed_block/jointed_block.toml", "--set lattice.particle_size=1.0 --set output.history_every=10"},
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

TEST(Stability, RunawayStepStopsWithClearMessageAndKeepsOutputs) {
  const auto dir = temp_dir("unstable");
  // Five times the stable estimate: the explicit scheme must blow up.
  const auto r = run_dlsm("run " + example("uniaxial/uniaxial.toml") + " -q --out '" + dir.string() +
                              "' --set lattice.particle_size=1.0 --set solver.time_step=2e-3",
                          dir / "log.txt");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("became unstable"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("safety_factor"), std::string::npos) << r.output;
  const auto s = summary(dir);
  EXPECT_EQ(s["status"], "unstable");
  const Csv h = read_csv(dir / "history.csv");
  EXPECT_GE(h.rows(), 1u);
  EXPECT_TRUE(std::filesystem::exists(dir / "resolved.toml"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
