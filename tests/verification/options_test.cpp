// Run-level checks of options that no bundled example exercises (issue 18): two materials in series, material
// changes mid-run (stiffness and time step), joint cohesion and tensile strength failing, URD dilation and
// its restart, time functions of fixes and gravity. Each expected value is computed here from its formula, on
// small models (each run well under a second).
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "dlsm/core/types.hpp"
#include "dlsm/lattice/lattice.hpp"
#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;
namespace fs = std::filesystem;

double tan_deg(double a) {
  return std::tan(a * std::numbers::pi / 180.0);
}

// Rows of history.csv of one stage.
std::vector<std::size_t> stage_rows(const Csv& h, const std::string& stage) {
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < h.rows(); ++r)
    if (h.cell(r, "stage") == stage) rows.push_back(r);
  return rows;
}

// A 4 x 4 x 20 m column, d = 1 m: the lower half of E1 = 1 GPa, the upper half of E2 = 3 GPa, nu = 0 (no
// lateral strain, so no Poisson mismatch at the interface). Pressure p on the top, the bottom fixed in z.
// Stage "stiffen" doubles both moduli.
const char* kSeries = R"([lattice]
particle_size = 1.0
[materials.soft]
E = 1.0e9
nu = 0.0
density = 2500.0
[materials.stiff]
E = 3.0e9
nu = 0.0
density = 2500.0
[[bodies]]
name = "lower"
material = "soft"
box = { min = [0.0, 0.0, 0.0], max = [4.0, 4.0, 10.0] }
[[bodies]]
name = "upper"
material = "stiff"
box = { min = [0.0, 0.0, 10.0], max = [4.0, 4.0, 20.0] }
[output]
history_every = 100
vtk = false
[[output.monitors]]
name = "top"
face = "z+"
[[output.monitors]]
name = "bottom"
face = "z-"
[[stages]]
name = "load"
until_ratio = 1e-9
max_steps = 200000
damping = { viscous = 100.0 }
[[stages.fix]]
face = "z-"
components = "z"
[[stages.pressure]]
face = "z+"
value = 1.0e6
[[stages]]
name = "stiffen"
until_ratio = 1e-9
max_steps = 200000
[stages.materials.soft]
E = 2.0e9
[stages.materials.stiff]
E = 6.0e9
)";

// u = sum L_i p / E_i over the two materials, L_i the length of material i between the outer particle
// layers: 9.5 m each (from the layer centres 0.5 m inside the faces to the interface); a bond across the
// interface is its two halves in series. The lattice's column is softer than the continuum by its free
// lateral faces: at nu = 0 (kn = ks = E d / 5, every bond force k l eps n under a uniform strain) the bonds
// crossing a horizontal plane of an n x n column, n^2 face bonds and 4 n (n - 1) edge bonds, each carry
// k d eps_zz, so the column carries (n^2 + 4 n (n - 1)) k d eps = E A_eff eps with A_eff = (n^2 + 4 n (n -
// 1)) d^2 / 5 = 12.8 m^2 for the 16 m^2 of its section: u = (A / A_eff) sum L_i p / E_i. Then the stage that
// doubles E halves u, and the time step follows the stiffest particle: dt = safety sqrt(2 m / sum(kn +
// |ks|)), an interior particle of the stiff half with its 18 bonds: dt = 0.5 sqrt(2 rho d^3 / (7.2 E d)).
TEST(Options, TwoMaterialsInSeriesAndAStageThatStiffensThem) {
  const auto dir = temp_dir("series");
  const auto out = dir / "o";
  const std::string file = write_case(dir, "series.toml", kSeries);
  const auto r = run_dlsm("run " + file + " -q --out '" + out.string() + "'", dir / "log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto h = read_csv(out / "history.csv");
  const auto s = summary(out);
  const double p = 1e6, L1 = 9.5, L2 = 9.5, rho = 2500, d = 1, n = 4;
  const double area_ratio = n * n / ((n * n + 4 * n * (n - 1)) / 5);
  auto du_at_end = [&](const Csv& hist, const std::string& stage) {
    const std::size_t last = stage_rows(hist, stage).back();
    return hist.at(last, "top.uz") - hist.at(last, "bottom.uz");
  };
  for (const auto& [stage, E1, E2] : {std::tuple{"load", 1e9, 3e9}, std::tuple{"stiffen", 2e9, 6e9}}) {
    const double expected = -area_ratio * (L1 * p / E1 + L2 * p / E2);
    const double measured = du_at_end(h, stage);
    std::printf("series %s: u %.9e m, expected %.9e m, error %+.2e\n", stage, measured, expected,
                measured / expected - 1);
    // The pressure loads every top particle alike but the columns at the column's edges are softer than the
    // mean (the top layer is not uniformly displaced): +0.29 % with one material (E2 = E1, below), +0.15 %
    // here. A bond across the interface at the arithmetic mean of the two stiffnesses instead of in series
    // would change u by 1.3 %.
    EXPECT_NEAR(measured / expected, 1.0, 0.004) << stage;
    const auto& st = s["stages"][stage == std::string("load") ? 0 : 1];
    const double dt = st["time_step"].get<double>();
    const double dt_expected = 0.5 * std::sqrt(2 * rho * d * d * d / (7.2 * E2 * d));
    EXPECT_NEAR(dt / dt_expected, 1.0, 1e-12) << stage;  // the same formula, in another order
  }
  // One material (E2 = E1 = 1 GPa): the same lattice factor, u = (A / A_eff) L p / E1.
  const auto one = dir / "one";
  ASSERT_EQ(
      run_dlsm("run " + file + " -q --set materials.stiff.E=1e9 --out '" + one.string() + "'", dir / "log")
          .exit_code,
      0);
  const double u_one = du_at_end(read_csv(one / "history.csv"), "load"),
               e_one = -area_ratio * (L1 + L2) * p / 1e9;
  std::printf("one material: u %.9e m, expected %.9e m, error %+.2e\n", u_one, e_one, u_one / e_one - 1);
  EXPECT_NEAR(u_one / e_one, 1.0, 0.004);
  fs::remove_all(dir);
}

// stages.check_every: an until_ratio stage measures its ratio every check_every steps (and at each history
// row), so with the rows far apart it ends on a multiple of check_every, and no earlier than with a check at
// every step (the first step whose ratio is below the target).
TEST(Options, UntilRatioStagesEndOnTheirChecks) {
  const auto dir = temp_dir("checkevery");
  const std::string file = write_case(dir, "series.toml", kSeries);
  long long steps_every[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const int every = k == 0 ? 1 : 7;
    const auto out = dir / ("o" + std::to_string(every));
    const auto r = run_dlsm(
        "run " + file +
            " -q --set output.history_every=1000000 --set stages.0.check_every=" + std::to_string(every) +
            " --set stages.1.check_every=" + std::to_string(every) + " --out '" + out.string() + "'",
        dir / "log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto s = summary(out);
    EXPECT_EQ(s["stages"][0]["end"], "until_ratio");
    steps_every[k] = s["stages"][0]["steps"].get<long long>();
  }
  std::printf("until_ratio 1e-9: %lld steps checking every step, %lld checking every 7\n", steps_every[0],
              steps_every[1]);
  EXPECT_EQ(steps_every[1] % 7, 0);
  EXPECT_GE(steps_every[1], steps_every[0]);
  fs::remove_all(dir);
}

// us_star in a run: a 4 x 4 x 3 m block (d = 1 m) in simple shear, every particle's velocity prescribed,
// (gamma' z, 0, 0) by layer, so u = gamma' t z e_x exactly and every particle's local strain is the uniform
// eps_xz = gamma / 2. A bond along n of length l then has u^s = l (eps n - (n.eps n) n): |u^s| = d gamma / 2
// for the bonds along x, z and the xy and yz diagonals, 0 for those along y and the xz diagonals. So those
// bonds, and only those, break in shear together, in the first step s whose displacement (gamma' s dt) gives
// d gamma / 2 >= u_s*; their count follows from the block's dimensions.
TEST(Options, ContinuumBondsBreakInShearAtUsStar) {
  std::string text = R"([lattice]
particle_size = 1.0
[materials.rock]
E = 1.0e9
nu = 0.2
density = 2500.0
us_star = 1.0e-5
[[bodies]]
name = "block"
material = "rock"
box = { min = [0.0, 0.0, 0.0], max = [4.0, 4.0, 3.0] }
[output]
history_every = 1
vtk = false
[[stages]]
name = "shear"
duration = 0.04
)";
  const double rate = 1e-3, us_star = 1e-5, d = 1;
  for (int layer = 0; layer < 3; ++layer) {
    const double z = 0.5 + layer;
    text += "[[stages.fix]]\nregion = { min = [-1.0, -1.0, " + std::to_string(z - 0.25) +
            "], max = [5.0, 5.0, " + std::to_string(z + 0.25) + "] }\ncomponents = \"xyz\"\nvelocity = [" +
            std::to_string(rate * z) + ", 0.0, 0.0]\n";
  }
  const auto dir = temp_dir("usstar");
  const auto out = dir / "o";
  const auto r = run_dlsm("run " + write_case(dir, "shear.toml", text) + " -q --out '" + out.string() + "'",
                          dir / "log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const double dt = summary(out)["time_step"].get<double>();
  const long nx = 4, ny = 4, nz = 3;
  const long expected =
      (nx - 1) * ny * nz + nx * ny * (nz - 1) + 2 * (nx - 1) * (ny - 1) * nz + 2 * nx * (ny - 1) * (nz - 1);
  const double first = std::ceil(2 * us_star / (d * rate * dt));
  const auto b = read_csv(out / "broken_bonds.csv");
  long shear = 0;
  for (std::size_t k = 0; k < b.rows(); ++k) {
    shear += b.cell(k, "mode") == "shear" && b.cell(k, "kind") == "continuum";
    // The step's strain is that of the displacement at its start, gamma' s dt (ties of the rounding: +-1).
    EXPECT_NEAR(b.at(k, "step"), first, 1.0) << "row " << k;
  }
  std::printf("us_star: %ld bonds broke in shear (expected %ld) at step %.0f (expected %.0f)\n", shear,
              expected, b.rows() ? b.at(0, "step") : -1.0, first);
  EXPECT_EQ(shear, expected);
  EXPECT_EQ(static_cast<long>(b.rows()), expected);
  EXPECT_EQ(summary(out)["continuum_bonds"].get<long>(),
            expected + (nx * (ny - 1) * nz + 2 * (nx - 1) * ny * (nz - 1)));
  fs::remove_all(dir);
}

// A 4 x 4 x 4 m block of rock on a fixed 4 x 4 x 2 m table, joined by a horizontal joint at z = 2 m (area
// A = 16 m^2); the joint's law and keys and the stages are each test's.
std::string block_on_table(const std::string& joint, const std::string& stages) {
  return R"([lattice]
particle_size = 1.0
[materials.rock]
E = 1.0e10
nu = 0.2
density = 2500.0
[[bodies]]
name = "table"
material = "rock"
box = { min = [0.0, 0.0, 0.0], max = [4.0, 4.0, 2.0] }
[[bodies]]
name = "block"
material = "rock"
box = { min = [0.0, 0.0, 2.0], max = [4.0, 4.0, 6.0] }
[[joints]]
name = "base"
plane = { dip = 0.0, dip_direction = 0.0, point = [2.0, 2.0, 2.0] }
)" + joint +
         R"(
[output]
history_every = 1
vtk = false
[[output.monitors]]
name = "block"
all = true
body = "block"
[[output.monitors]]
name = "sole"
face = "z-"
body = "block"
)" + stages;
}

const char* kTableFixed = R"(
[[stages.fix]]
all = true
body = "table"
components = "xyz"
)";

// Pull-apart: the block pulled up rigidly at v; the joint (kn = 1 GPa/m) breaks when its normal stress
// reaches sigma_t, so the largest force it transmits is sigma_t A. The force rises by kn A v dt a step and
// the bonds (all stretched alike) break in the step that passes sigma_t: the peak lies in [sigma_t A - kn A v
// dt, sigma_t A]. Afterwards (broken, open) it carries nothing. Direct shear: the block pressed by p, then
// moved rigidly along x; the joint (c, phi) breaks at c A + F tan(phi), F = p A the normal force, and then
// slides at F tan(phi).
TEST(Options, JointCohesionAndTensileStrengthFailAtTheirLoads) {
  const double A = 16, kn = 1e9, v = 0.01, sigma_t = 1e5, c = 2e5, phi = 30, p = 1e5;
  const auto dir = temp_dir("jointfail");
  {
    const std::string text = block_on_table(
        "kn = 1.0e9\nks = 1.0e9\nfriction = 30.0\ncohesion = 2.0e5\ntensile_strength = 1.0e5\n",
        "[[stages]]\nname = \"pull\"\nduration = 0.02\n" + std::string(kTableFixed) +
            "[[stages.fix]]\nall = true\nbody = \"block\"\ncomponents = \"xyz\"\nvelocity = [0.0, 0.0, "
            "0.01]\n");
    const auto out = dir / "pull";
    const auto r = run_dlsm("run " + write_case(dir, "pull.toml", text) + " -q --out '" + out.string() + "'",
                            dir / "log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto h = read_csv(out / "history.csv");
    const double dt = summary(out)["time_step"].get<double>();
    double peak = 0;
    for (std::size_t k = 0; k < h.rows(); ++k) peak = std::max(peak, -h.at(k, "block.fz"));
    const double expected = sigma_t * A;
    std::printf("pull-apart: peak %.6e N, sigma_t A %.6e N (%+.2e), step increment %.2e N\n", peak, expected,
                peak / expected - 1, kn * A * v * dt);
    EXPECT_LE(peak, expected * (1 + 1e-12));
    EXPECT_GE(peak, expected - kn * A * v * dt * (1 + 1e-9));
    EXPECT_EQ(summary(out)["global"]["broken_joint_bonds"].get<int>(),
              summary(out)["global"]["joint_bonds"].get<int>());
    EXPECT_EQ(h.at(h.rows() - 1, "block.fz"), 0.0);  // broken and open: no force at all
  }
  {
    // Pressed rigidly by delta = v t1 (every joint bond compressed alike: F = kn A delta = p A), then moved
    // rigidly along x at the same height.
    const std::string text = block_on_table(
        "kn = 1.0e9\nks = 1.0e9\nfriction = 30.0\ncohesion = 2.0e5\ntensile_strength = 1.0e5\n",
        "[[stages]]\nname = \"press\"\nduration = 0.01\n" + std::string(kTableFixed) +
            "[[stages.fix]]\nall = true\nbody = \"block\"\ncomponents = \"xyz\"\nvelocity = [0.0, 0.0, "
            "-0.01]\n"
            "[[stages]]\nname = \"shear\"\nduration = 0.05\n" +
            std::string(kTableFixed) +
            "[[stages.fix]]\nall = true\nbody = \"block\"\ncomponents = \"xyz\"\nvelocity = [0.01, 0.0, "
            "0.0]\n");
    const auto out = dir / "shear";
    const auto r = run_dlsm("run " + write_case(dir, "shear.toml", text) + " -q --out '" + out.string() + "'",
                            dir / "log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto h = read_csv(out / "history.csv");
    const double dt = summary(out)["time_step"].get<double>();
    const auto rows = stage_rows(h, "shear");
    const std::size_t pressed = rows.front() - 1;
    const double F = kn * A * v * h.at(pressed, "time"), ks = 1e9;
    EXPECT_NEAR(h.at(rows.back(), "block.fz") / F, 1.0, 1e-9);  // the joint's normal force, kn A delta
    double peak = 0;
    for (std::size_t k : rows) peak = std::max(peak, -h.at(k, "block.fx"));
    const double expected = c * A + F * tan_deg(phi), residual = -h.at(rows.back(), "block.fx");
    std::printf(
        "direct shear: F %.6e N (p A %.6e); peak %.6e N (c A + F tan phi %.6e, %+.2e), residual %.6e N "
        "(F tan phi %.6e, %+.2e)\n",
        F, p * A, peak, expected, peak / expected - 1, residual, F * tan_deg(phi),
        residual / (F * tan_deg(phi)) - 1);
    // The shear force rises by ks A v dt a step, all bonds alike; after the break the bonds slide at F
    // tan(phi) (rounding: 1e-9).
    EXPECT_LE(peak, expected * (1 + 1e-9));
    EXPECT_GE(peak, expected - ks * A * v * dt * (1 + 1e-9));
    EXPECT_NEAR(residual / (F * tan_deg(phi)), 1.0, 1e-9);
    EXPECT_EQ(summary(out)["global"]["broken_joint_bonds"].get<int>(),
              summary(out)["global"]["joint_bonds"].get<int>());
  }
  fs::remove_all(dir);
}

// URD dilation: the block pressed by p, then sheared along x at v (z free). The joint (psi = 10, phi = 30,
// u_cs = 3e-4 m) lifts the block by tan(psi) (min(u, u_cs) - u_res), u_res = p tan(phi) / ks the elastic
// shear displacement at which sliding starts; the sole of the block (table fixed) rises by exactly that once
// the block has followed. Then the same run stopped in the shear stage and resumed ends bitwise equal.
const std::string kUrdJoint =
    "law = \"urd\"\nkn = 1.0e9\nks = 1.0e9\nfriction = 30.0\ndilation = 10.0\ndilation_limit = 3.0e-4\n";
const std::string kUrdStages =
    "[[stages]]\nname = \"press\"\nuntil_ratio = 1e-9\ndamping = { local = 0.7 }\n" +
    std::string(kTableFixed) +
    "[[stages.pressure]]\nface = \"z+\"\nbody = \"block\"\nvalue = 1.0e5\n"
    "[[stages]]\nname = \"shear\"\nduration = 0.6\n"
    "[[stages.fix]]\nall = true\nbody = \"table\"\ncomponents = \"xyz\"\n"
    "[[stages.fix]]\nall = true\nbody = \"block\"\ncomponents = \"x\"\nvelocity = [0.001, 0.0, 0.0]\n";

TEST(Options, UrdDilationLiftsTheBlockAndResumesBitwise) {
  const double p = 1e5, ks = 1e9, phi = 30, psi = 10, u_cs = 3e-4, v = 0.001;
  const auto dir = temp_dir("urd");
  const std::string file = write_case(dir, "urd.toml", block_on_table(kUrdJoint, kUrdStages));
  const auto full = dir / "full";
  const auto r = run_dlsm("run " + file + " -q --out '" + full.string() + "'", dir / "log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto h = read_csv(full / "history.csv");
  const auto rows = stage_rows(h, "shear");
  const double z0 = h.at(rows.front() - 1, "sole.uz"), t0 = h.at(rows.front() - 1, "time");
  const double x0 = h.at(rows.front() - 1, "block.ux");
  const double u_res = p * tan_deg(phi) / ks;
  // The lift against u on the rising part (u_res to u_cs, its outer fifths left out): a straight line of
  // slope tan(psi) through u_res. The block, free in z, follows the joint with a lag (its mass on the joint
  // springs, omega = sqrt(kn A / M) = 316 1/s, under local damping 0.7) and oscillates about the line by up
  // to 2 %: a least-squares line of its 1000 rows averages that out. Slope: 1 % (measured -0.25 %); onset:
  // the lag, v / omega = 3.2e-6 m, 5 % of u_res (measured +2.5 %). Then on the plateau (u > u_cs, settled)
  // the lift is tan(psi) (u_cs - u_res): 5e-4 (measured -2.0e-4, the joint bonds' normal forces, and so their
  // u_res, are not all equal on the elastic block).
  double n = 0, su = 0, sl = 0, suu = 0, sul = 0;
  for (std::size_t k : rows) {
    const double u = h.at(k, "block.ux") - x0, lift = h.at(k, "sole.uz") - z0;
    EXPECT_NEAR(u, v * (h.at(k, "time") - t0), 1e-12);  // the fix moves it rigidly
    if (u > u_res + 0.2 * (u_cs - u_res) && u < u_cs - 0.2 * (u_cs - u_res)) {
      n += 1;
      su += u;
      sl += lift;
      suu += u * u;
      sul += u * lift;
    }
  }
  ASSERT_GT(n, 500);
  const double slope = (n * sul - su * sl) / (n * suu - su * su), onset = -(sl - slope * su) / n / slope;
  const double end_lift = h.at(rows.back(), "sole.uz") - z0, plateau = tan_deg(psi) * (u_cs - u_res);
  std::printf(
      "URD: slope %.6f (tan psi %.6f, %+.2e), onset %.4e m (u_res %.4e, %+.2e), plateau %.6e m "
      "(%.6e, %+.2e)\n",
      slope, tan_deg(psi), slope / tan_deg(psi) - 1, onset, u_res, onset / u_res - 1, end_lift, plateau,
      end_lift / plateau - 1);
  EXPECT_NEAR(slope / tan_deg(psi), 1.0, 0.01);
  EXPECT_NEAR(onset / u_res, 1.0, 0.05);
  EXPECT_NEAR(end_lift / plateau, 1.0, 5e-4);
  EXPECT_GT(h.at(rows.back(), "block.ux") - x0, 1.5 * u_cs);  // the run went onto the plateau

  const auto part = dir / "part";
  const long long stop = summary(full)["stages"][0]["steps"].get<long long>() + 1000;
  const auto a = run_dlsm(
      "run " + file + " -q --out '" + part.string() + "' --stop-after " + std::to_string(stop), dir / "log2");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "' -q", dir / "log3");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  expect_same_run(full, part);
  fs::remove_all(dir);
}

// A free 3 x 3 x 3 m block (no bonds strained: it moves rigidly). Stage "ramp": every particle's x velocity
// prescribed v ramp(t) over T, for 2T: u = v (t - T/2). Stage "pulse": v sin^2(pi t / T) for t < T, the stage
// 1.5 T long: u grows by v T / 2. Stage "fall": no fix, gravity g ramped over 2T, for T (still on the ramp):
// u_z = -g t^3 / (6 2T).
const char* kFree = R"([lattice]
particle_size = 1.0
[materials.rock]
E = 1.0e9
nu = 0.2
density = 2500.0
[[bodies]]
name = "block"
material = "rock"
box = { min = [0.0, 0.0, 0.0], max = [3.0, 3.0, 3.0] }
[output]
history_every = 1
vtk = false
[[output.monitors]]
name = "block"
all = true
[[stages]]
name = "ramp"
duration = 0.1
[[stages.fix]]
all = true
components = "x"
velocity = [0.5, 0.0, 0.0]
time_function = { type = "ramp", duration = 0.05 }
[[stages]]
name = "pulse"
duration = 0.075
[[stages.fix]]
all = true
components = "x"
velocity = [0.5, 0.0, 0.0]
time_function = { type = "sin2_pulse", duration = 0.05 }
[[stages]]
name = "fall"
duration = 0.05
fix = []
gravity = [0.0, 0.0, -10.0]
gravity_ramp = { type = "ramp", duration = 0.1 }
)";

TEST(Options, TimeFunctionsGiveTheDisplacementOfTheirIntegral) {
  const double v = 0.5, T = 0.05, g = 10;
  const auto dir = temp_dir("timefn");
  const auto out = dir / "o";
  const auto r = run_dlsm("run " + write_case(dir, "free.toml", kFree) + " -q --out '" + out.string() + "'",
                          dir / "log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto h = read_csv(out / "history.csv");
  const double dt = summary(out)["time_step"].get<double>();
  const auto ramp = stage_rows(h, "ramp"), pulse = stage_rows(h, "pulse"), fall = stage_rows(h, "fall");
  // Stage lengths are whole steps: the stages end at the times recorded, not exactly at 2T, 1.5T, T.
  const double t1 = h.at(ramp.back(), "time"), t2 = h.at(pulse.back(), "time") - t1,
               t3 = h.at(fall.back(), "time") - t1 - t2;
  const double u1 = h.at(ramp.back(), "block.ux"), u2 = h.at(pulse.back(), "block.ux") - u1;
  const double u3 = h.at(fall.back(), "block.uz") - h.at(pulse.back(), "block.uz");
  const double e1 = v * (t1 - T / 2), e2 = v * T / 2, e3 = -g * t3 * t3 * t3 / (6 * 2 * T);
  std::printf(
      "time functions (dt %.3e s): ramp %.9e / %.9e (%+.2e), sin2 %.9e / %.9e (%+.2e), gravity ramp "
      "%.9e / %.9e (%+.2e)\n",
      dt, u1, e1, u1 / e1 - 1, u2, e2, u2 / e2 - 1, u3, e3, u3 / e3 - 1);
  (void)t2;
  // Velocities are prescribed at mid-step: the midpoint rule, exact for the ramp's two linear pieces, and in
  // the step that holds its kink at T off by at most v dt^2 / (8 T) (plus the rounding of ~240 additions);
  // for sin^2, exact but for the step that straddles T (its tail, at most v dt (pi dt / T)^2, relative to
  // v T / 2: 2 pi^2 (dt / T)^3). Gravity is integrated by the central difference from rest:
  // u_N = g dt^3 (N^3 - N) / (6 T') against the integral g (N dt)^3 / (6 T'), relative error exactly 1/N^2
  // (T' = 2T the ramp's duration; to the rounding of the sums, 1e-9).
  EXPECT_NEAR(u1, e1, v * dt * dt / (8 * T) + 1e-15);
  EXPECT_NEAR(u2 / e2, 1.0, 2 * std::pow(std::numbers::pi, 2) * std::pow(dt / T, 3));
  // history.csv prints 10 digits: the stage's steps N from its times, t = N dt from the exact time step.
  const double N = std::round(t3 / dt), e3_exact = -g * std::pow(N * dt, 3) / (6 * 2 * T);
  EXPECT_NEAR(u3 / e3_exact, 1.0 - 1.0 / (N * N), 1e-9);
  fs::remove_all(dir);
}

// The VTK files of a real run, read by VTK's own reader (/usr/bin/python3, python3-vtk9): for every
// output.bonds mode, the particle frame's fields (name: components) and point count, the bond frame's cells
// (every continuum bond in "all", the broken ones in "joints_and_broken", no file in "none") and fields, the
// joint triangles; and each row of broken_bonds.csv is a cell of the bond frame at that reference midpoint,
// in state 1 (continuum) or not 0 (joint: broken, then sliding or open). The run: tests/data/
// restart_sliding.toml, whose block breaks continuum and joint bonds as it slides.
constexpr const char* kVtkScript = R"PY(
import sys, glob, os
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
d = sys.argv[1]
def load(path):
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()
def fields(data):
    return ' '.join('%s:%d' % (data.GetArrayName(k), data.GetArray(k).GetNumberOfComponents())
                    for k in range(data.GetNumberOfArrays()))
parts = sorted(glob.glob(os.path.join(d, 'vtk', 'particles_*.vtu')))
bonds = sorted(glob.glob(os.path.join(d, 'vtk', 'bonds_*.vtu')))
print('frames %d %d' % (len(parts), len(bonds)))
g = load(parts[-1])
print('particles %d %s' % (g.GetNumberOfPoints(), fields(g.GetPointData())))
if bonds:
    b = load(bonds[-1])
    print('bonds %d %s' % (b.GetNumberOfCells(), fields(b.GetCellData())))
    disp = g.GetPointData().GetArray('displacement')
    kind = b.GetCellData().GetArray('kind')
    state = b.GetCellData().GetArray('state')
    for c in range(b.GetNumberOfCells()):
        ids = b.GetCell(c).GetPointIds()
        mid = [0.0, 0.0, 0.0]
        for k in (0, 1):
            p = b.GetPoint(ids.GetId(k))
            u = disp.GetTuple3(ids.GetId(k))
            for a in range(3):
                mid[a] += 0.5 * (p[a] - u[a])
        print('cell %d %d %.9g %.9g %.9g' % (kind.GetValue(c), state.GetValue(c), mid[0], mid[1], mid[2]))
j = load(os.path.join(d, 'joints.vtu'))
print('joints %d %s' % (j.GetNumberOfCells(), fields(j.GetCellData())))
)PY";

struct BondCell {
  int kind, state;
  Vec3 mid;
};

TEST(Options, VtkFramesOfARunHoldTheirFieldsAndTheBrokenBonds) {
  if (std::system("/usr/bin/python3 -c 'import vtkmodules.vtkIOXML' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-vtk9 is not installed";
  const auto dir = temp_dir("vtkrun");
  const std::string script = write_case(dir, "read.py", kVtkScript);
  const std::string file = std::string(DLSM_SOURCE_DIR) + "/tests/data/restart_sliding.toml";
  for (const std::string mode : {"all", "joints_and_broken", "none"}) {
    SCOPED_TRACE(mode);
    const auto out = dir / mode;
    const auto r = run_dlsm("run " + file + " -q --set output.vtk=true --set output.bonds=\\\"" + mode +
                                "\\\" --out '" + out.string() + "'",
                            dir / "log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto s = summary(out);
    const auto res = toml::parse_file((out / "resolved.toml").string());
    const auto listing = run_command("/usr/bin/python3 '" + script + "' '" + out.string() + "'", dir / "py");
    ASSERT_EQ(listing.exit_code, 0) << listing.output;
    std::istringstream is(listing.output);
    std::string line, word;
    std::vector<BondCell> cells;
    long particles = -1, bond_cells = -1, triangles = -1, frames = -1, bond_frames = -1;
    std::string particle_fields, bond_fields, joint_fields;
    while (std::getline(is, line)) {
      std::istringstream ls(line);
      ls >> word;
      if (word == "frames") ls >> frames >> bond_frames;
      if (word == "particles") {
        ls >> particles;
        std::getline(ls, particle_fields);
      }
      if (word == "bonds") {
        ls >> bond_cells;
        std::getline(ls, bond_fields);
      }
      if (word == "joints") {
        ls >> triangles;
        std::getline(ls, joint_fields);
      }
      if (word == "cell") {
        BondCell c{};
        ls >> c.kind >> c.state >> c.mid.x() >> c.mid.y() >> c.mid.z();
        cells.push_back(c);
      }
    }
    // One frame at the end of the one stage (snapshot_every = 0).
    EXPECT_EQ(frames, 1);
    EXPECT_EQ(particles, s["particles"].get<long>());
    EXPECT_EQ(particle_fields, " displacement:3 velocity:3 stress:9 strain:9 body:1 fixed:1 id:1");
    EXPECT_EQ(triangles, res["derived"]["joints"]["base"]["triangles"].value<long>().value_or(-1));
    EXPECT_EQ(joint_fields, " joint:1");
    const long continuum = s["continuum_bonds"].get<long>(), joint = s["global"]["joint_bonds"].get<long>();
    const auto broken = read_csv(out / "broken_bonds.csv");
    long broken_continuum = 0;
    for (std::size_t k = 0; k < broken.rows(); ++k) broken_continuum += broken.cell(k, "kind") == "continuum";
    ASSERT_GT(broken_continuum, 0);
    ASSERT_GT(broken.rows(), static_cast<std::size_t>(broken_continuum));  // joint bonds broke too
    if (mode == "none") {
      EXPECT_EQ(bond_frames, 0);
      continue;
    }
    EXPECT_EQ(bond_frames, frames);
    EXPECT_EQ(bond_fields, " kind:1 state:1 normal_force:1 shear_force:1 joint:1");
    long n_continuum = 0, n_broken = 0, n_joint = 0;
    for (const auto& c : cells) {
      n_continuum += c.kind == 0;
      n_broken += c.kind == 0 && c.state == 1;
      n_joint += c.kind == 1;
    }
    EXPECT_EQ(n_joint, joint);
    EXPECT_EQ(n_broken, broken_continuum);
    EXPECT_EQ(n_continuum, mode == "all" ? continuum : broken_continuum);
    EXPECT_EQ(bond_cells, n_continuum + n_joint);
    // Each broken bond of the csv (position to 6 digits) is a cell of its kind, broken.
    for (std::size_t k = 0; k < broken.rows(); ++k) {
      const Vec3 x(broken.at(k, "x"), broken.at(k, "y"), broken.at(k, "z"));
      const int kind = broken.cell(k, "kind") == "continuum" ? 0 : 1;
      const bool found = std::any_of(cells.begin(), cells.end(), [&](const BondCell& c) {
        return c.kind == kind && (kind == 0 ? c.state == 1 : c.state != 0) && (c.mid - x).norm() < 1e-5 * 12;
      });
      EXPECT_TRUE(found) << "broken bond " << k << " at " << x.transpose();
    }
  }
  fs::remove_all(dir);
}

// dlsm sweep --values on the 30-degree incline of tests/data/sweep_incline.toml: phi = 20 slides, 40 holds.
// The damped release (local damping 0.8: the net force is cut to 0.2 of itself while the block accelerates)
// of 1 s gives the sliding block v = 0.2 g (sin a - tan(phi) cos a) t, g = |(5, 0, -8.66)|; the stable one
// comes to rest. sweep.csv and sweep.json hold the same rows, each run's directory holds its history, and the
// plots are written.
TEST(Options, SweepValuesWritesItsRowsAndPlots) {
  const auto dir = temp_dir("sweepvalues");
  const std::string file = std::string(DLSM_SOURCE_DIR) + "/tests/data/sweep_incline.toml";
  const auto r = run_dlsm("sweep " + file +
                              " --parameter stages.1.joints.base.friction --values 20,40 --monitor block"
                              " --criterion velocity --threshold 1e-4 --out '" +
                              dir.string() + "'",
                          dir / "log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(read_file(dir / "sweep.json"));
  const auto csv = read_csv(dir / "sweep.csv");
  ASSERT_EQ(j["rows"].size(), 2u);
  ASSERT_EQ(csv.rows(), 2u);
  EXPECT_EQ(j["parameter"], "stages.1.joints.base.friction");
  EXPECT_EQ(j["criterion"], "velocity");
  EXPECT_FALSE(j.contains("critical"));  // no bisection
  const double g = std::hypot(5.0, 8.66), a = std::atan2(5.0, 8.66);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& row = j["rows"][k];
    const double phi = row["value"];
    EXPECT_EQ(csv.at(k, "value"), phi);
    EXPECT_NEAR(csv.at(k, "velocity"), row["velocity"].get<double>(),
                1e-9 * row["velocity"].get<double>() + 1e-300);
    EXPECT_EQ(csv.at(k, "stable"), row["stable"].get<bool>() ? 1 : 0);
    EXPECT_TRUE(fs::exists(dir / row["dir"].get<std::string>() / "history.csv"));
    const double v_slide = 0.2 * g * (std::sin(a) - tan_deg(phi) * std::cos(a)) * 1.0;
    std::printf("sweep --values: phi %.0f velocity %.6e m/s (sliding block: %.6e)\n", phi,
                row["velocity"].get<double>(), v_slide);
    if (phi < 30) {
      EXPECT_FALSE(row["stable"].get<bool>());
      // The joint's bonds do not all slide at once and the block settles on its springs first: 3 %.
      EXPECT_NEAR(row["velocity"].get<double>() / v_slide, 1.0, 0.03);
    } else {
      EXPECT_TRUE(row["stable"].get<bool>());
      EXPECT_LT(row["velocity"].get<double>(), 1e-4);
    }
  }
  EXPECT_EQ(j["stable_fraction"].get<double>(), 0.5);
  for (const char* png : {"displacement_history.png", "final_vs_value.png"})
    EXPECT_GT(fs::exists(dir / png) ? fs::file_size(dir / png) : 0u, 1000u) << png;
  fs::remove_all(dir);
}

// --resume with --set: a key that defines the model, or a stage already run or started, is refused with the
// key named (exit 2); a later stage's key is taken.
TEST(Options, ResumeRefusesSetsThatChangeTheModel) {
  const auto dir = temp_dir("resumeset");
  // press 200 steps, shear (stopped in it at step 300), then a third stage "rest".
  const std::string stages =
      "[[stages]]\nname = \"press\"\nsteps = 200\ndamping = { local = 0.7 }\n" + std::string(kTableFixed) +
      "[[stages]]\nname = \"shear\"\nsteps = 200\n"
      "[[stages.fix]]\nall = true\nbody = \"block\"\ncomponents = \"x\"\nvelocity = [0.001, 0.0, 0.0]\n"
      "[[stages]]\nname = \"rest\"\nsteps = 100\n";
  const std::string file = write_case(dir, "urd.toml", block_on_table(kUrdJoint, stages));
  const auto out = dir / "o";
  ASSERT_EQ(
      run_dlsm("run " + file + " -q --stop-after 300 --out '" + out.string() + "'", dir / "log").exit_code,
      0);
  const std::string ck = " '" + (out / "checkpoint.h5").string() + "' -q ";
  for (const std::string set : {"materials.rock.E=2e10", "joints.0.friction=20", "lattice.particle_size=0.5",
                                "solver.safety_factor=0.2", "stages.0.steps=100", "stages.1.steps=300"}) {
    const auto r = run_dlsm("run --resume" + ck + "--set " + set, dir / "log2");
    EXPECT_EQ(r.exit_code, 2) << set << ": " << r.output;
    const std::string key = set.substr(0, set.find('.'));
    const std::string named = key != "stages" ? "'" + key + "'" : set[7] == '0' ? "stage 1" : "stage 2";
    EXPECT_NE(r.output.find(named), std::string::npos) << set << ": " << r.output;
  }
  const auto ok = run_dlsm("run --resume" + ck + "--set stages.2.steps=50", dir / "log3");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_EQ(summary(out)["stages"][2]["steps"], 50);
  EXPECT_EQ(summary(out)["steps"], 450);
  fs::remove_all(dir);
}

// A free 3 x 3 x 3 m block (no fix) pushed on its top face by a pressure p sin^2(pi t / T) (a pressure's
// time_function), with the case's own time step (solver.time_step = 1e-4 s, T = 100 steps): its momentum
// gains the pulse's impulse, p A T / 2 (A = 9 m^2: nine face particles of d^2), so its mean velocity ends at
// -p A T / (2 M), M = 27 rho d^3 (loads at the step's start: sum_k sin^2(pi k / 100) = 50 exactly; to the
// rounding, 1e-9). The internal bond forces cancel in the momentum whatever waves the pulse sets off.
TEST(Options, PressurePulseGivesItsImpulseWithTheCasesTimeStep) {
  const std::string text = std::string(kFree).substr(0, std::string(kFree).find("[[stages]]")) + R"(
[solver]
time_step = 1.0e-4
[[stages]]
name = "pulse"
duration = 0.0125
[[stages.pressure]]
face = "z+"
value = 1.0e5
time_function = { type = "sin2_pulse", duration = 0.01 }
)";
  const auto dir = temp_dir("pulse");
  const auto out = dir / "o";
  const auto r = run_dlsm("run " + write_case(dir, "pulse.toml", text) + " -q --out '" + out.string() + "'",
                          dir / "log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = summary(out);
  EXPECT_EQ(s["time_step"].get<double>(), 1e-4);
  EXPECT_EQ(s["steps"].get<long>(), 125);  // duration / time step
  const auto h = read_csv(out / "history.csv");
  const double p = 1e5, A = 9, T = 0.01, M = 27 * 2500.0;
  const double vz = h.at(h.rows() - 1, "block.vz"), expected = -p * A * T / (2 * M);
  std::printf("pressure pulse: mean vz %.9e m/s, -p A T / (2M) %.9e m/s (%+.2e)\n", vz, expected,
              vz / expected - 1);
  EXPECT_NEAR(vz / expected, 1.0, 1e-9);
  fs::remove_all(dir);
}

// examples/uniaxial (10 x 10 x 20 m, p = 1 MPa on the top, E = 1 GPa) at d = 0.5 m on both lattices: E and nu
// from the face monitors over the distances between the outer particle layers (L - d for cubic II; for bcc,
// whose cell a = 2d/sqrt(3) does not divide the box, the layers' positions from the lattice itself). Before
// the bcc springs got their per-family weights (docs/CONVENTIONS.md), bcc gave nu 16-19 % low.
TEST(Options, UniaxialExampleOnBothLatticesRecoversEAndNu) {
  const double p = 1e6, E = 1e9, d = 0.5;
  for (const char* type : {"cubic2", "bcc"}) {
    LatticeSpec spec;
    spec.type = std::string(type) == "bcc" ? LatticeType::kBcc : LatticeType::kCubic2;
    spec.d = d;
    Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
    for (const auto& x : lattice_points(spec, Vec3::Zero(), {{Vec3::Zero(), Vec3(10, 10, 20)}})) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    const Vec3 span = hi - lo;
    for (double nu : {0.1, 0.2, 0.25}) {
      const auto dir = temp_dir(std::string("uniaxial_") + type);
      std::ostringstream args;
      args << "run " << example("uniaxial/uniaxial.toml") << " -q --threads 1 --out '" << dir.string()
           << "' --set lattice.type=\\\"" << type << "\\\" --set lattice.particle_size=" << d
           << " --set materials.rock.nu=" << nu << " --set output.vtk=false";
      const auto r = run_dlsm(args.str(), dir / "log.txt");
      ASSERT_EQ(r.exit_code, 0) << r.output;
      const auto sum = summary(dir);
      const auto& m = sum["monitors"];
      const double ez = (m["top"]["uz"].get<double>() - m["bottom"]["uz"].get<double>()) / span.z();
      const double ex = (m["east"]["ux"].get<double>() - m["west"]["ux"].get<double>()) / span.x();
      const double ey = (m["north"]["uy"].get<double>() - m["south"]["uy"].get<double>()) / span.y();
      const double E_error = -p / ez / E - 1, nu_x = -ex / ez / nu - 1, nu_y = -ey / ez / nu - 1;
      std::printf("uniaxial %s d = %.2f nu = %.2f: E error %+.4f, nu error %+.4f / %+.4f\n", type, d, nu,
                  E_error, nu_x, nu_y);
      // The free lateral faces are softer than the bulk (docs/VERIFICATION.md, "Where the uniaxial error
      // comes from"): about -0.67/n in E at nu = 0.2, n the particles (cubic II: 20) or cells (bcc: 17.3)
      // across: -3.4 %, -3.9 %; measured -3.2 to -3.8 % (cubic II), -3.4 to -4.4 % (bcc). The faces also
      // change the lateral strain: nu +0.7 % (cubic II), +0.3 to +1.8 % (bcc). Bounds for both lattices: E
      // within -5 % to 0, nu within the 3 % of ExampleUniaxial.
      EXPECT_LT(E_error, 0.0) << type << " nu = " << nu;
      EXPECT_GT(E_error, -0.05) << type << " nu = " << nu;
      EXPECT_LT(std::abs(nu_x), 0.03) << type << " nu = " << nu;
      EXPECT_LT(std::abs(nu_y), 0.03) << type << " nu = " << nu;
      fs::remove_all(dir);
    }
  }
}

}  // namespace
}  // namespace dlsm
