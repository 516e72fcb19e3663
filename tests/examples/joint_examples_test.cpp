// Verification runs of the dlsm program on the paper's joint examples: 3.1 (jointed block under uniaxial
// pressure, examples/jointed_block) and 3.2 (sliding block, examples/sliding_block). The analytic answers are
// computed from the values in each run's resolved.toml, so the tests follow the case files.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

// ---------------------------------------------------------------------------------------------------------
// 3.1: u = (L - d) p / E + p / kn^J (Eq. 44) for kn^J = ks^J = 10, 50, 100, 1000 MPa/m. CI runs d = 0.5 m
// (20 x 20 x 40 particles, ~20 s a run); the example's d = 0.25 m and the d = 1 m column of the error table
// come from scripts/verify_joint_examples.sh (docs/VERIFICATION.md). Tolerance 2 %, the bound: the
// lattice's free lateral faces are softer than its bulk (surface particles miss bonds), which makes the block
// part of u too large; it grows with kn^J, where the block's share of u grows (measured at d = 0.5 m:
// +0.12 % at 10 MPa/m to +0.68 % at 1000 MPa/m; at d = 1 m up to +1.33 %). The joint part p/kn^J is
// represented almost exactly (A^D sums to the joint's area).
// The same runs check the bond-cutting report: the areas A^D of the cut bonds add up to the joint's area.
TEST(ExampleJointedBlock, TopDisplacementMatchesEq44AndCutAreaAddsUp) {
  for (double kn : {10e6, 50e6, 100e6, 1000e6}) {
    const auto dir = temp_dir("jointed_block");
    std::ostringstream args;
    args << "run " << example("jointed_block/jointed_block.toml") << " -q --threads 2 --out '" << dir.string()
         << "' --set joints.0.kn=" << kn << " --set joints.0.ks=" << kn
         << " --set output.vtk=false --set lattice.particle_size=0.5";
    const auto r = run_dlsm(args.str(), dir / "log.txt");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto in = toml::parse_file((dir / "resolved.toml").string());
    const double E = toml_number(in["materials"]["rock"]["E"]);
    const double d = toml_number(in["lattice"]["particle_size"]);
    const double kn_in = toml_number(in["joints"][0]["kn"]);
    const double p = toml_number(in["stages"][0]["pressure"][0]["value"]);
    const double L =
        toml_number(in["bodies"][0]["box"]["max"][2]) - toml_number(in["bodies"][0]["box"]["min"][2]);
    const double analytic = (L - d) * p / E + p / kn_in;
    const auto s = summary(dir);
    const auto& m = s["monitors"];
    const double u = -(m["top"]["uz"].get<double>() - m["bottom"]["uz"].get<double>());
    std::printf(
        "jointed block kn=%.0f MPa/m d=%.2f: u %.6g m, Eq. 44 %.6g m, error %+.4f, %d steps, %.1f s\n",
        kn_in / 1e6, d, u, analytic, u / analytic - 1, s["steps"].get<int>(),
        s["wall_seconds"].get<double>());
    EXPECT_NEAR(u / analytic, 1.0, 0.02) << "kn = " << kn_in;

    // [derived.joints.joint]: sum of A^D over the cut bonds vs the joint's area inside the model (100 m^2).
    const auto jt = in["derived"]["joints"]["joint"];
    const double represented = toml_number(jt["represented_area"]),
                 in_model = toml_number(jt["area_in_model"]);
    EXPECT_GT(in_model, 0.0);
    // A^D = S / n^TC per triangle (Eq. 23) adds up to the triangles' area: 1 - 3.5e-14 measured at d = 0.5 m
    // (1 920 bonds); bound 1e-12, the rounding of the sum.
    EXPECT_NEAR(represented / in_model, 1.0, 1e-12)
        << "represented " << represented << ", in model " << in_model;
    EXPECT_EQ(jt["triangles_without_bonds"].value<std::int64_t>().value_or(-1), 0);
    std::filesystem::remove_all(dir);
  }
}

// ---------------------------------------------------------------------------------------------------------
// 3.2: sliding distance u = 1/2 g (sin a - tan phi cos a) t^2 (Eq. 45), t and u counted from the start of the
// "slide" stage (the "settle" stage before it brings the block to rest on the unloaded joint springs).
struct SlideRun {
  double t0 = 0, u0 = 0;       // time and block displacement at the release
  std::vector<double> t, u;    // after the release
  double accel = 0;            // analytic acceleration along x
  double max_abs_u_total = 0;  // largest |u| of the block over the whole run, from t = 0 of the run
};

SlideRun run_sliding_block(double settle_friction, double friction, const std::filesystem::path& dir,
                           const std::string& extra = "") {
  std::ostringstream args;
  // One thread: 810 particles are too few for a second thread to pay off.
  args << "run " << example("sliding_block/sliding_block.toml") << " -q --threads 1 --out '" << dir.string()
       << "' --set stages.0.joints.base.friction=" << settle_friction
       << " --set stages.1.joints.base.friction=" << friction << " " << extra;
  const auto r = run_dlsm(args.str(), dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  SlideRun out;
  const auto in = toml::parse_file((dir / "resolved.toml").string());
  // Gravity is set in stage 0 and inherited by the slide; the table is horizontal and gravity tilted.
  const double gx = toml_number(in["stages"][0]["gravity"][0]),
               gz = toml_number(in["stages"][0]["gravity"][2]);
  const double g = std::hypot(gx, gz), alpha = std::atan2(gx, -gz);
  const double phi = toml_number(in["stages"][1]["joints"]["base"]["friction"]) * std::numbers::pi / 180.0;
  out.accel = g * (std::sin(alpha) - std::tan(phi) * std::cos(alpha));

  const Csv h = read_csv(dir / "history.csv");
  const std::size_t ct = h.col("time"), cu = h.col("block.ux"), cy = h.col("block.uy"),
                    cz = h.col("block.uz");
  std::size_t first = h.rows();
  for (std::size_t k = 0; k < h.rows(); ++k) {
    const auto& row = h.values[k];
    out.max_abs_u_total =
        std::max(out.max_abs_u_total, std::sqrt(row[cu] * row[cu] + row[cy] * row[cy] + row[cz] * row[cz]));
    if (h.cell(k, "stage") == "slide" && first == h.rows()) first = k;
  }
  EXPECT_GT(first, 0u) << "no slide rows in history.csv";
  if (first == 0 || first == h.rows()) return out;
  // The last "settle" row is written at the end of that stage: the release.
  out.t0 = h.values[first - 1][ct];
  out.u0 = h.values[first - 1][cu];
  for (std::size_t k = first - 1; k < h.rows(); ++k) {
    out.t.push_back(h.values[k][ct] - out.t0);
    out.u.push_back(h.values[k][cu] - out.u0);
  }
  return out;
}

double interpolate(const std::vector<double>& t, const std::vector<double>& u, double at) {
  for (std::size_t k = 1; k < t.size(); ++k)
    if (t[k] >= at) return u[k - 1] + (at - t[k - 1]) / (t[k] - t[k - 1]) * (u[k] - u[k - 1]);
  ADD_FAILURE() << "history ends at t = " << (t.empty() ? 0.0 : t.back()) << " s, before " << at << " s";
  return NAN;
}

// Tolerance 3 % (the paper shows the curves, not a number). Undamped, the stiff point contacts make the block
// vibrate while it slides, which lowers the mean friction a little: about +0.8 % at phi = 30 deg, < 0.1 % at
// 10 and 20 deg (see the case file).
TEST(ExampleSlidingBlock, SlidingDistanceMatchesEq45) {
  for (double phi : {10.0, 20.0, 30.0}) {
    const auto dir = temp_dir("sliding_block");
    const SlideRun s = run_sliding_block(89.0, phi, dir);
    for (double t : {0.5, 1.0}) {
      const double u = interpolate(s.t, s.u, t), analytic = 0.5 * s.accel * t * t;
      std::printf("sliding block phi=%.0f t=%.2f s: u %.6g m, Eq. 45 %.6g m, error %+.4f\n", phi, t, u,
                  analytic, u / analytic - 1);
      EXPECT_NEAR(u / analytic, 1.0, 0.03) << "phi = " << phi << ", t = " << t;
    }
    std::filesystem::remove_all(dir);
  }
}

// The same in large kinematics (solver.kinematics = "large": the joint bonds in the frame that turns with the
// block and the table, the URD law's history in that frame), at the lowest and the highest friction: the
// same tolerance as in small kinematics (docs/VERIFICATION.md: +0.02 % and +1.45 % at 1 s, against +0.02 %
// and +0.81 % in small; the 30-degree slide's friction-induced vibration).
TEST(ExampleSlidingBlock, SlidingDistanceMatchesEq45InLargeKinematics) {
  for (double phi : {10.0, 30.0}) {
    const auto dir = temp_dir("sliding_block_large");
    const SlideRun s = run_sliding_block(89.0, phi, dir, "--set solver.kinematics=large");
    for (double t : {0.5, 1.0}) {
      const double u = interpolate(s.t, s.u, t), analytic = 0.5 * s.accel * t * t;
      std::printf("large kinematics: sliding block phi=%.0f t=%.2f s: u %.6g m, Eq. 45 %.6g m, error %+.4f\n",
                  phi, t, u, analytic, u / analytic - 1);
      EXPECT_NEAR(u / analytic, 1.0, 0.03) << "phi = " << phi << ", t = " << t;
    }
    std::filesystem::remove_all(dir);
  }
}

// phi = 50 deg > alpha = 45 deg: the block must stay at rest. It settles with its own friction (from 89 deg
// the drop to 50 deg at the release makes bonds slip, see the case file) and then must move less than 1 % of
// the particle size, over the whole run as well as after the release.
void block_stays_at_rest(const std::string& extra) {
  const auto dir = temp_dir("sliding_block_stable");
  const SlideRun s = run_sliding_block(50.0, 50.0, dir, extra);
  ASSERT_LT(s.accel, 0.0);
  const auto in = toml::parse_file((dir / "resolved.toml").string());
  const double d = toml_number(in["lattice"]["particle_size"]);
  double max_slide = 0;
  for (double u : s.u) max_slide = std::max(max_slide, std::abs(u));
  std::printf(
      "sliding block phi=50: max |u_x| after release %.3g m, max |u| of the run %.3g m (d = %.2f m)\n",
      max_slide, s.max_abs_u_total, d);
  ASSERT_GT(s.t.size(), 10u);
  EXPECT_GE(s.t.back(), 1.0);
  // After the release the bonds that slip as the friction drops from 89 to 50 deg move the block by
  // 6.1e-9 m (small kinematics) and 7.6e-9 m (large); a block that slid would move millimetres in the 1 s.
  // Bound 1e-7 m. Over the whole run it settles on its joint springs and shortens under its own weight,
  // rho g h (1/kn^J + h / (2E)) = 4.2e-5 m for its 10 m: 2.8e-5 m measured; bound 1e-4 m.
  EXPECT_LT(max_slide, 1e-7);
  EXPECT_LT(s.max_abs_u_total, 1e-4);
  // The block's joint is its footprint: the cut bonds represent exactly that area (rounding: 1e-12).
  const auto jt = in["derived"]["joints"]["base"];
  EXPECT_NEAR(toml_number(jt["represented_area"]) / toml_number(jt["area_in_model"]), 1.0, 1e-12);
  std::filesystem::remove_all(dir);
}

// The stable case, in small and in large kinematics.
TEST(ExampleSlidingBlock, BlockStaysAtRestWhenFrictionExceedsSlope) {
  for (const char* extra : {"", "--set solver.kinematics=large"}) {
    SCOPED_TRACE(extra);
    block_stays_at_rest(extra);
  }
}

}  // namespace
}  // namespace dlsm
